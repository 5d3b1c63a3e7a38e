//! The service brake's law: when to ask for the brake, and how much ([`super`] says why).

use crate::estimate::RateEstimator;
use crate::limits::GOVERNOR_BAND;

/// Roll-back speed against the demand beyond which the roll-back stop may start \[m/s\]:
/// well above any roll-back of a healthy machine (a hill start's, a shift's).
pub const ROLL_BACK_STOP_M_S: f64 = 0.5;
/// Acceleration against the demand that marks the drive as losing \[m/s²\].
pub const LOSING_ACCEL_M_S2: f64 = 0.05;
/// Below this speed the stopped machine counts as standing \[m/s\].
pub const STANDING_M_S: f64 = 0.01;
/// How long the stopped machine is held before the brake is tried off \[s\].
pub const HOLD_S: f64 = 1.0;
/// Ramp of the brake to its capacity in the roll-back stop \[s\]: the motor, coupled to the
/// wheels through the engaged gear, must follow the deceleration with its inertia
/// feed-forward, or its inertia (`eta J_m R²`, more than the vehicle's own in gear 1) pushes
/// against the brake through the drive.
pub const STOP_RAMP_S: f64 = 1.0;
/// After a second roll-back under the same demand, how long the machine is held before the
/// brake is tried off again \[s\].
pub const LATCH_HOLD_S: f64 = 5.0;
/// Speed in the demand's direction at which a held machine counts as driven by its drive
/// against the brake \[m/s\]: the drive holds the grade, and the brake is let go.
pub const DRIVING_M_S: f64 = 0.05;
/// The governor's lead on the predicted speed is bounded by half its band: a lock-up that
/// drags the motor up, or a long brake lag, would otherwise brake far below the limit.
pub const GOVERNOR_LEAD_BAND_FRACTION: f64 = 0.5;
/// Release ramp of the brake \[s\].
pub const RELEASE_S: f64 = 1.0;

/// Below this modelled brake torque \[N·m\] a released brake counts as off.
pub const BRAKE_OFF_NM: f64 = 1e-3;

/// Why the brake is asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BrakeCause {
    /// Not asked for.
    None,
    /// The speed governor's second stage.
    Governor,
    /// The roll-back stop.
    RollBack,
    /// The safe stop of a fault reaction.
    SafeStop,
}

/// What the brake law sees at one sample: only measured speeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeInputs {
    /// Sample time \[s\].
    pub t_s: f64,
    /// The motor speed the governor trusts \[rad/s\] (measured, or substituted from the output
    /// through the clamped gear when the motor's sensor is lost).
    pub omega_gov_rad_s: f64,
    /// Vehicle speed estimates \[m/s\] from the readings the controller trusts (the output's,
    /// and the motor's through a clamped gear); `NaN` for one that is not available.
    pub speed_m_s: [f64; 2],
    /// The controller's estimate of the vehicle's acceleration \[m/s²\].
    pub accel_m_s2: f64,
    /// The drive-torque demand \[N·m\].
    pub demand_nm: f64,
    /// A fault reaction has taken the drive torque away: stop the machine.
    pub safe_stop: bool,
    /// A fault is latched: the machine drives forward only (its limp), and a roll-back is
    /// stopped whatever the demand.
    pub fault: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Hold {
    Off,
    /// Braking to a stop against a roll-back under a demand of this sign, since `since`.
    Stopping {
        dir: f64,
        since: f64,
    },
    /// Standing, held since `since`.
    Held {
        dir: f64,
        since: f64,
    },
    /// Being tried off since `since`.
    Releasing {
        dir: f64,
        since: f64,
    },
    /// Held until the demand leaves direction `dir`, braking since `since`.
    Latched {
        dir: f64,
        since: f64,
    },
}

/// The brake law's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServiceBrake {
    max_nm: f64,
    theta_b_s: f64,
    speed_max_rad_s: f64,
    gov_rate: RateEstimator,
    hold: Hold,
    /// Roll-back stops since the demand was last not forward.
    strikes: u8,
    /// Start of the safe stop \[s\].
    stop_since_s: Option<f64>,
}

impl ServiceBrake {
    /// The law for a brake of capacity `max_nm` and lag `theta_b_s` on a motor whose speed
    /// limit is `speed_max_rad_s`.
    pub const fn new(max_nm: f64, theta_b_s: f64, speed_max_rad_s: f64) -> Self {
        Self {
            max_nm,
            theta_b_s,
            speed_max_rad_s,
            gov_rate: RateEstimator::new(crate::paper::constants::ACCEL_FILTER_TAU_S),
            hold: Hold::Off,
            strikes: 0,
            stop_since_s: None,
        }
    }

    /// Whether the roll-back stop is under way (stopping, holding, or trying the brake off):
    /// the machine is losing against the grade, and no shift should start.
    pub fn holding(&self) -> bool {
        self.hold != Hold::Off
    }

    /// The brake command \[N·m\] and its cause at one sample.
    pub fn step(&mut self, i: &BrakeInputs) -> (f64, BrakeCause) {
        if !i.t_s.is_finite() {
            return (0.0, BrakeCause::None);
        }
        let gov = self.governor(i);
        let hold = self.roll_back(i);
        let stop = if i.safe_stop {
            let t0 = *self.stop_since_s.get_or_insert(i.t_s);
            self.max_nm * ((i.t_s - t0) / crate::paper::fault::FAULT_RAMP_S).clamp(0.0, 1.0)
        } else {
            self.stop_since_s = None;
            0.0
        };
        if stop > 0.0 && stop >= hold.max(gov) {
            (stop, BrakeCause::SafeStop)
        } else if hold >= gov && hold > 0.0 {
            (hold, BrakeCause::RollBack)
        } else if gov > 0.0 {
            (gov, BrakeCause::Governor)
        } else {
            (0.0, BrakeCause::None)
        }
    }

    fn governor(&mut self, i: &BrakeInputs) -> f64 {
        let w = libm::fabs(i.omega_gov_rad_s);
        if !w.is_finite() {
            return 0.0;
        }
        let rate = self.gov_rate.update(i.t_s, w);
        let band = GOVERNOR_BAND * self.speed_max_rad_s;
        let bound = GOVERNOR_LEAD_BAND_FRACTION * band;
        let lead = (self.theta_b_s * rate).clamp(-bound, bound);
        let predicted = w + if lead.is_finite() { lead } else { 0.0 };
        let w0 = self.speed_max_rad_s - 0.25 * band;
        let w1 = self.speed_max_rad_s - 0.125 * band;
        self.max_nm * ((predicted - w0) / (w1 - w0)).clamp(0.0, 1.0)
    }

    fn roll_back(&mut self, i: &BrakeInputs) -> f64 {
        // Only a forward (traction) demand has a direction of travel: a negative demand while
        // moving forward is a braking demand, which the brake must not turn into a stop.
        // (With a fault latched the machine limps forward, whatever a driver reading the faulty
        // sensor asks for: a roll-back is stopped all the same.)
        let dir = if i.fault || (i.demand_nm.is_finite() && i.demand_nm > 0.0) {
            1.0
        } else {
            0.0
        };
        // The speed the roll-back is judged on: of the trusted estimates, the one that rolls
        // back least (the slower one without a demand), so that one reading alone does not
        // brake the machine.
        let [v0, v1] = i.speed_m_s;
        let v = match (v0.is_finite(), v1.is_finite()) {
            (true, true) if dir != 0.0 => {
                if dir * v0 >= dir * v1 {
                    v0
                } else {
                    v1
                }
            }
            (true, true) => {
                if libm::fabs(v0) <= libm::fabs(v1) {
                    v0
                } else {
                    v1
                }
            }
            (true, false) => v0,
            (false, true) => v1,
            (false, false) => f64::NAN,
        };
        let a = i.accel_m_s2;
        if dir == 0.0 {
            // The demand left forward: the next roll-back is a first strike again.
            self.strikes = 0;
        }
        let t = i.t_s;
        loop {
            match self.hold {
                Hold::Off => {
                    let away = v.is_finite()
                        && dir != 0.0
                        && -dir * v > ROLL_BACK_STOP_M_S
                        && -dir * a > LOSING_ACCEL_M_S2;
                    if !away {
                        return 0.0;
                    }
                    self.strikes = self.strikes.saturating_add(1);
                    self.hold = if self.strikes > 1 {
                        Hold::Latched { dir, since: t }
                    } else {
                        Hold::Stopping { dir, since: t }
                    };
                }
                Hold::Stopping { dir: d, .. }
                | Hold::Held { dir: d, .. }
                | Hold::Latched { dir: d, .. }
                    if dir != d || (v.is_finite() && d * v > DRIVING_M_S) =>
                {
                    // The demand has left that direction, or the drive moves the machine its
                    // way against the brake: it can hold the machine after all.
                    return self.let_go(t, d);
                }
                Hold::Stopping { dir: d, since } => {
                    if v.is_finite() && libm::fabs(v) < STANDING_M_S {
                        self.hold = Hold::Held { dir: d, since: t };
                        return self.max_nm;
                    }
                    return self.max_nm * ((t - since) / STOP_RAMP_S).min(1.0);
                }
                Hold::Held { dir: d, since } => {
                    if t - since >= HOLD_S {
                        return self.let_go(t, d);
                    }
                    return self.max_nm;
                }
                Hold::Releasing { dir: d, since } => {
                    let x = (t - since) / RELEASE_S;
                    if x >= 1.0 {
                        self.hold = Hold::Off;
                        continue;
                    }
                    // Rolling away again under the same demand: the second strike.
                    if dir == d && v.is_finite() && -d * v > ROLL_BACK_STOP_M_S {
                        self.hold = Hold::Off;
                        continue;
                    }
                    return self.max_nm * (1.0 - x);
                }
                Hold::Latched { dir: d, since } => {
                    if t - since >= LATCH_HOLD_S {
                        // Tried off again, after a longer hold: the drive may have come back.
                        return self.let_go(t, d);
                    }
                    return self.max_nm * ((t - since) / STOP_RAMP_S).min(1.0);
                }
            }
        }
    }

    fn let_go(&mut self, t_s: f64, dir: f64) -> f64 {
        self.hold = Hold::Releasing { dir, since: t_s };
        self.max_nm
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const W_MAX: f64 = 400.0;

    fn brake() -> ServiceBrake {
        ServiceBrake::new(20_000.0, 0.1, W_MAX)
    }

    fn at(t_s: f64, w: f64, v: f64, demand: f64) -> BrakeInputs {
        at_accel(t_s, w, v, 0.0, demand)
    }

    fn at_accel(t_s: f64, w: f64, v: f64, a: f64, demand: f64) -> BrakeInputs {
        BrakeInputs {
            t_s,
            omega_gov_rad_s: w,
            speed_m_s: [v, f64::NAN],
            accel_m_s2: a,
            demand_nm: demand,
            safe_stop: false,
            fault: false,
        }
    }

    #[test]
    fn the_governor_brakes_only_beyond_three_quarters_of_its_band() {
        let band = GOVERNOR_BAND * W_MAX;
        // A steady speed: no lead.
        for (w, want) in [
            (W_MAX - band, 0.0),
            (W_MAX - 0.25 * band, 0.0),
            (W_MAX - 0.1875 * band, 0.5),
            (W_MAX - 0.125 * band, 1.0),
            (W_MAX, 1.0),
        ] {
            let mut b = brake();
            let mut out = (0.0, BrakeCause::None);
            for k in 0..100 {
                out = b.step(&at(k as f64 * 0.01, w, 5.0, 1000.0));
            }
            assert!((out.0 - want * 20_000.0).abs() < 1e-6, "{w}: {out:?}");
        }
    }

    #[test]
    fn the_governor_leads_by_one_brake_lag() {
        // Speeding up at 10 rad/s² from just below the brake's start: the prediction is
        // theta_b * 10 = 1 rad/s ahead once the rate estimate has settled.
        let band = GOVERNOR_BAND * W_MAX;
        let w0 = W_MAX - 0.25 * band;
        let mut b = brake();
        let mut out = (0.0, BrakeCause::None);
        for k in 0..=200 {
            let t = k as f64 * 0.001;
            out = b.step(&at(t, w0 - 2.0 + 10.0 * t, 5.0, 1000.0));
        }
        // At t = 0.2 s: w = w0, predicted w0 + 1, a fraction 1/(band/8) of the capacity.
        let want = 20_000.0 * 1.0 / (0.125 * band);
        assert!((out.0 - want).abs() < 1e-3 * want, "{out:?} vs {want}");
        assert_eq!(out.1, BrakeCause::Governor);
    }

    #[test]
    fn a_machine_losing_against_the_grade_is_stopped_held_and_tried_off() {
        let mut b = brake();
        // Rolling back, gaining speed at 1 m/s², under a forward demand.
        let mut t = 0.0;
        let mut v = 0.0;
        let mut cmd = 0.0;
        while cmd == 0.0 {
            t += 0.01;
            v -= 0.01;
            cmd = b.step(&at_accel(t, 0.0, v, -1.0, 5000.0)).0;
        }
        assert!(
            -v > ROLL_BACK_STOP_M_S && -v < ROLL_BACK_STOP_M_S + 0.03,
            "{v}"
        );
        // Ramped to capacity over STOP_RAMP_S (one sample in), until it stands, then held for
        // HOLD_S, then released over RELEASE_S.
        assert!((cmd - 20_000.0 * 0.01 / STOP_RAMP_S).abs() < 1e-6, "{cmd}");
        // Braked to a stand in 0.3 s.
        let (t_brake, v_brake) = (t, v);
        let t_stop = t + 0.3;
        let mut ramped = 0.0;
        let mut last = cmd;
        while t < t_stop + HOLD_S + RELEASE_S + 0.1 {
            t += 0.01;
            v = (v_brake * (1.0 - (t - t_brake) / 0.3)).min(0.0);
            last = b.step(&at(t, 0.0, v, 5000.0)).0;
            if t < t_stop - 0.01 {
                // Still ramping: it never falls back.
                assert!(last >= ramped, "{t}");
                ramped = last;
            } else if t > t_stop + 0.01 && t < t_stop + HOLD_S - 0.01 {
                // Standing: held with the whole capacity.
                assert_eq!(last, 20_000.0, "{t}");
            }
        }
        assert_eq!(last, 0.0);
    }

    #[test]
    fn a_second_roll_back_is_held_longer_and_let_go_when_the_demand_drops_or_the_drive_wins() {
        let mut b = brake();
        let roll = |b: &mut ServiceBrake, t0: f64| {
            let mut t = t0;
            let mut v = 0.0;
            loop {
                t += 0.01;
                v -= 0.01;
                if b.step(&at_accel(t, 0.0, v, -1.0, 5000.0)).0 > 0.0 {
                    return t;
                }
            }
        };
        let t = roll(&mut b, 0.0);
        // Stands, held, released.
        let mut t2 = t;
        while t2 < t + 0.1 + HOLD_S + RELEASE_S + 0.1 {
            t2 += 0.01;
            b.step(&at(t2, 0.0, 0.0, 5000.0));
        }
        let t = roll(&mut b, t2);
        // Held for LATCH_HOLD_S while the demand stays forward (once the ramp is through)...
        let t0 = t;
        let mut tk = t + STOP_RAMP_S + 0.05;
        while tk < t0 + LATCH_HOLD_S - 0.05 {
            assert_eq!(b.step(&at(tk, 0.0, 0.0, 5000.0)).0, 20_000.0, "{tk}");
            tk += 0.01;
        }
        // ...then tried off again.
        let t = t0 + LATCH_HOLD_S + 0.01;
        b.step(&at(t, 0.0, 0.0, 5000.0));
        assert_eq!(b.step(&at(t + RELEASE_S + 0.01, 0.0, 0.0, 5000.0)).0, 0.0);

        let latched = |b: &mut ServiceBrake| {
            let t = roll(b, 0.0);
            let mut t2 = t;
            while t2 < t + 0.1 + HOLD_S + RELEASE_S + 0.1 {
                t2 += 0.01;
                b.step(&at(t2, 0.0, 0.0, 5000.0));
            }
            let t = roll(b, t2) + 2.0;
            assert_eq!(b.step(&at(t, 0.0, 0.0, 5000.0)).0, 20_000.0);
            t
        };
        // A latched hold lets go at once when the demand drops to zero...
        let mut b = brake();
        let t = latched(&mut b);
        b.step(&at(t + 0.01, 0.0, 0.0, 0.0));
        assert_eq!(b.step(&at(t + RELEASE_S + 0.02, 0.0, 0.0, 0.0)).0, 0.0);
        // ...or when the drive moves the machine forward against it.
        let mut b = brake();
        let t = latched(&mut b);
        b.step(&at(t + 0.01, 0.0, 2.0 * DRIVING_M_S, 5000.0));
        assert_eq!(b.step(&at(t + RELEASE_S + 0.02, 0.0, 0.1, 5000.0)).0, 0.0);
    }

    #[test]
    fn a_change_of_direction_is_not_a_roll_back() {
        // Moving backward at 3 m/s, the forward demand slowing it down.
        let mut b = brake();
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let v = -3.0 + 1.0 * t;
            assert_eq!(
                b.step(&at_accel(t, 0.0, v, 1.0, 5000.0)),
                (0.0, BrakeCause::None)
            );
        }
    }

    #[test]
    fn one_reading_alone_does_not_brake() {
        // The output reads a roll-back, the motor through the gear does not.
        let mut b = brake();
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let i = BrakeInputs {
                t_s: t,
                omega_gov_rad_s: 100.0,
                speed_m_s: [-t, 2.0],
                accel_m_s2: -1.0,
                demand_nm: 5000.0,
                safe_stop: false,
                fault: false,
            };
            assert_eq!(b.step(&i).0, 0.0);
        }
    }

    #[test]
    fn a_safe_stop_ramps_the_brake_to_its_capacity_over_the_fault_ramp() {
        let mut b = brake();
        let ramp = crate::paper::fault::FAULT_RAMP_S;
        let mut i = at(1.0, 100.0, 3.0, 5000.0);
        i.safe_stop = true;
        assert_eq!(b.step(&i), (0.0, BrakeCause::None));
        i.t_s = 1.0 + 0.5 * ramp;
        let (half, cause) = b.step(&i);
        assert!((half - 10_000.0).abs() < 1e-6);
        assert_eq!(cause, BrakeCause::SafeStop);
        i.t_s = 1.0 + 2.0 * ramp;
        assert_eq!(b.step(&i).0, 20_000.0);
    }

    #[test]
    fn with_a_fault_latched_a_roll_back_is_stopped_whatever_the_demand() {
        let mut b = brake();
        let mut t = 0.0;
        let mut v = 0.0;
        let mut out = (0.0, BrakeCause::None);
        while v > -1.0 {
            t += 0.01;
            v -= 0.01;
            let mut i = at_accel(t, 0.0, v, -1.0, -3000.0);
            i.fault = true;
            out = b.step(&i);
        }
        assert_eq!(out.1, BrakeCause::RollBack);
        // The same without a fault: a braking demand, no stop.
        let mut b = brake();
        for k in 1..100 {
            let t = k as f64 * 0.01;
            assert_eq!(b.step(&at_accel(t, 0.0, -t, -1.0, -3000.0)).0, 0.0);
        }
    }
}
