//! Shift management: which gear, when, and whether to power-shift or interrupt traction.
//!
//! Xiang et al., section "Shift management": friction in the clutches is the price of a power
//! shift, so "the powershift shall only occur when the vehicle is uphill and at a low velocity
//! to avoid the roll down situation"; everywhere else the oncoming gear is engaged after the
//! off-going one is fully disengaged (an interrupted shift, [`crate::interrupted`]).
//!
//! ## Gear choice
//!
//! From the measured output speed `v = r w_v` and the drive-torque demand `T_d*`, with
//! `A_k(v) = eta R_k min(T_max, P_max / (R_k w_v))` the drive torque gear k can deliver:
//!
//! * **upshift 1 → 2** when `v >= v_up` and `T_d* <= f_up A_2(v)` (gear 2 can carry the
//!   demand), or whenever gear 1 turns the motor above `f_w w_max`;
//! * **downshift 2 → 1** when `v <= v_down`, or on kick-down: `T_d* > f_kd A_2(v)` while
//!   gear 1 delivers more (`A_1 > 1.05 A_2`, below the motor's corner speed) and `v < v_up`;
//! * never into a gear that would turn the motor above `f_w w_max` (the downshift is held);
//! * at the speed limit in gear 1, gear 2 only if it can hold the speed against the estimated
//!   resistance (`A_2 >= 1.05 T̂_v`); otherwise gear 1 is held at its governed top speed;
//! * never the upshift while rolling back (`v < -0.05 m/s`);
//! * braking (`T_d* <= 0`) downhill, no shift while the interruption would speed the machine
//!   up by more than 0.5 m/s (`g |ĝ| t_int`): the gear's motor braking is the only brake;
//! * not before `dwell_s` has passed since the last shift ended, nor within `dwell_s` of a
//!   refusal.
//!
//! The hysteresis is `v_down < v_up` and `f_up < f_kd`; the dwell bounds the shift rate when
//! both are crossed back and forth.
//!
//! ## Kind of shift
//!
//! The resistance is estimated in drive, where the engaged clutch sticks and
//! `(J_v + K R J_m) dw_v = K T_m - T_v` (notes, section 1; `K = eta R`, or `R / eta` when
//! the wheels drive the gearbox, [`crate::limits::wheel_gain`]): with the controller's
//! modelled motor torque and its estimated acceleration, `T̂_v = K T_m - (J_v + K R J_m) â_v`,
//! low-passed over [`RESISTANCE_FILTER_S`], and reported as an equivalent grade
//! `ĝ = T̂_v / (m g r)` (rolling resistance included). Then, in this order:
//!
//! 1. no positive demand: **interrupted** (there is no traction to keep, and a power shift
//!    needs positive torque);
//! 1. no resistance estimate yet (the first `5 theta_m` of a run): **power**, the choice that
//!    cannot roll the machine back;
//! 1. `ĝ >= g_power` and `v <= v_power`: **power** (the paper's rule, uphill at low speed);
//! 1. `ĝ > 0` and the speed lost during an interruption, `g ĝ t_int`, would leave less than
//!    [`STOP_MARGIN_M_S`]: **power** (the machine would stop or roll back). `t_int` is
//!    [`ShiftManager::interruption_s`]: the interrupted shift's own phases, with the
//!    synchronisation's length from the slip it must remove, and a margin;
//! 1. otherwise **interrupted**, because the grade is below `g_power` or the speed above
//!    `v_power`.
//!
//! [`KindRule`] can fix the kind instead.

use crate::{ConfigError, Decision, Gear, KindReason, ShiftKind};
use powershift_plant::{MachineParams, Range, RangeError};

/// Time constant of the resistance estimate's low-pass filter \[s\].
pub const RESISTANCE_FILTER_S: f64 = 0.5;
/// Margin on the estimated length of an interrupted shift \[-\].
pub const INTERRUPTION_MARGIN: f64 = 1.25;
/// Speed below which the machine counts as rolling back \[m/s\].
pub const ROLLBACK_SPEED_M_S: f64 = 0.05;
/// Largest speed gain an interrupted shift may cause while braking downhill \[m/s\].
pub const BRAKE_SPEED_GAIN_MAX_M_S: f64 = 0.5;
/// Speed an interrupted shift must leave the machine at least with \[m/s\].
pub const STOP_MARGIN_M_S: f64 = 0.3;
/// Kick-down needs gear 1 to deliver this much more than gear 2 \[-\].
pub const KICKDOWN_GAIN: f64 = 1.05;

/// How the kind of shift is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KindRule {
    /// By grade and speed (the module's rule).
    Auto,
    /// Always a power shift.
    Power,
    /// Always an interrupted shift.
    Interrupted,
}

/// Settings of the shift manager. Every field states its unit; [`ManagerConfig::new`] gives
/// the defaults, derived from the machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ManagerConfig {
    /// The controller's model of the machine.
    pub model: MachineParams,
    /// Upshift speed `v_up` \[m/s\]. Default 45 % of gear 1's top speed (2.0 m/s for the 10 t
    /// wheel loader, the paper's upshift).
    pub upshift_speed_m_s: f64,
    /// Downshift speed `v_down` \[m/s\], below `v_up`. Default 25 % of gear 1's top speed.
    pub downshift_speed_m_s: f64,
    /// Minimum time in gear after a shift, and the wait after a refusal \[s\]. Default 2 s.
    pub dwell_s: f64,
    /// `f_up`: an upshift waits while the demand exceeds this fraction of what gear 2 can
    /// deliver \[-\]. Default 0.8.
    pub upshift_torque_fraction: f64,
    /// `f_kd`: kick-down when the demand exceeds this fraction of what gear 2 can deliver
    /// \[-\]. Default 1.0.
    pub kickdown_torque_fraction: f64,
    /// `f_w`: the motor-speed fraction that forces an upshift and holds a downshift \[-\].
    /// Default 0.9.
    pub motor_speed_fraction: f64,
    /// How the kind is chosen. Default [`KindRule::Auto`].
    pub kind_rule: KindRule,
    /// `g_power`: equivalent grade from which a power shift is chosen \[%\]. Default 6 %.
    pub power_grade_min_percent: f64,
    /// `v_power`: speed up to which a power shift is chosen \[m/s\]. Default 75 % of gear 1's top
    /// speed.
    pub power_speed_max_m_s: f64,
}

/// Allowed shift speeds \[m/s\].
pub const SPEED_RANGE: Range = Range::closed(0.0, 60.0);
/// Allowed dwell time \[s\].
pub const DWELL_RANGE: Range = Range::closed(0.0, 60.0);
/// Allowed torque fractions \[-\].
pub const FRACTION_RANGE: Range = Range::open_closed(0.0, 2.0);
/// Allowed motor-speed fraction \[-\].
pub const MOTOR_FRACTION_RANGE: Range = Range::closed(0.5, 0.95);
/// Allowed power-shift grade threshold \[%\].
pub const GRADE_RANGE: Range = Range::closed(-100.0, 100.0);

impl ManagerConfig {
    /// Defaults for `model`.
    pub fn new(model: MachineParams) -> Self {
        let top1 = gear_top_speed_m_s(&model, Gear::First);
        Self {
            model,
            upshift_speed_m_s: 0.45 * top1,
            downshift_speed_m_s: 0.25 * top1,
            dwell_s: 2.0,
            upshift_torque_fraction: 0.8,
            kickdown_torque_fraction: 1.0,
            motor_speed_fraction: 0.9,
            kind_rule: KindRule::Auto,
            power_grade_min_percent: 6.0,
            power_speed_max_m_s: 0.75 * top1,
        }
    }

    /// Checks every setting against its range, the hysteresis of the thresholds, and the model.
    pub fn validate(&self) -> Result<(), ConfigError> {
        crate::check_config(
            &self.model,
            &[
                ("upshift_speed_m_s", self.upshift_speed_m_s, SPEED_RANGE),
                ("downshift_speed_m_s", self.downshift_speed_m_s, SPEED_RANGE),
                ("dwell_s", self.dwell_s, DWELL_RANGE),
                (
                    "upshift_torque_fraction",
                    self.upshift_torque_fraction,
                    FRACTION_RANGE,
                ),
                (
                    "kickdown_torque_fraction",
                    self.kickdown_torque_fraction,
                    FRACTION_RANGE,
                ),
                (
                    "motor_speed_fraction",
                    self.motor_speed_fraction,
                    MOTOR_FRACTION_RANGE,
                ),
                (
                    "power_grade_min_percent",
                    self.power_grade_min_percent,
                    GRADE_RANGE,
                ),
                ("power_speed_max_m_s", self.power_speed_max_m_s, SPEED_RANGE),
            ],
        )?;
        // The hysteresis: the thresholds may not cross, or a speed between them would hunt.
        RangeError::check(
            "downshift_speed_m_s",
            self.downshift_speed_m_s,
            Range {
                hi_closed: false,
                ..Range::closed(0.0, self.upshift_speed_m_s)
            },
        )?;
        RangeError::check(
            "kickdown_torque_fraction",
            self.kickdown_torque_fraction,
            Range::closed(self.upshift_torque_fraction, 2.0),
        )?;
        Ok(())
    }

    /// Validates the settings into a runnable manager starting in `gear`.
    pub fn build(&self, gear: Gear) -> Result<ShiftManager, ConfigError> {
        self.validate()?;
        let p = &self.model;
        Ok(ShiftManager {
            cfg: *self,
            ratio: [p.total_ratio(Gear::First), p.total_ratio(Gear::Second)],
            j_v: p.j_v_kg_m2(),
            weight_nm: p.mass_kg * p.gravity_m_s2 * p.wheel_radius_m,
            gear,
            ramp_s: crate::interrupted::DEFAULT_RAMP_S,
            t_free_s: f64::NEG_INFINITY,
            resistance_nm: 0.0,
            resistance_samples: 0,
            resistance_t_s: 0.0,
        })
    }
}

/// Top speed of `gear` at the motor's speed limit \[m/s\].
pub fn gear_top_speed_m_s(p: &MachineParams, gear: Gear) -> f64 {
    p.motor_speed_max_rad_s * p.wheel_radius_m / p.total_ratio(gear)
}

/// What the manager wants at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wish {
    /// The gear to shift to, if a shift is to start now.
    pub to: Option<Gear>,
    /// Why.
    pub decision: Decision,
}

/// Runtime form of the shift manager.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftManager {
    cfg: ManagerConfig,
    ratio: [f64; 2],
    j_v: f64,
    weight_nm: f64,
    gear: Gear,
    /// Torque ramp time of the interrupted shift \[s\].
    ramp_s: f64,
    /// No shift starts before this time (the dwell after a shift or a refusal).
    t_free_s: f64,
    resistance_nm: f64,
    resistance_samples: u32,
    resistance_t_s: f64,
}

impl ShiftManager {
    /// Drive torque gear `g` can deliver at wheel speed `omega_v` \[N·m\].
    pub fn available_nm(&self, g: Gear, omega_v_rad_s: f64) -> f64 {
        let p = &self.cfg.model;
        let r = self.ratio[g.index()];
        let w_m = libm::fabs(r * omega_v_rad_s);
        let t = if w_m * p.motor_torque_max_nm > p.motor_power_max_w {
            p.motor_power_max_w / w_m
        } else {
            p.motor_torque_max_nm
        };
        p.eta * r * t
    }

    /// The gear decision at time `t_s` in `gear` (not shifting), at wheel speed `omega_v`
    /// with demand `demand_nm`; `requested` is a gear asked from outside.
    pub fn decide(
        &mut self,
        t_s: f64,
        gear: Gear,
        omega_m_rad_s: f64,
        omega_v_rad_s: f64,
        demand_nm: f64,
        requested: Option<Gear>,
    ) -> Wish {
        self.gear = gear;
        let c = &self.cfg;
        let v = omega_v_rad_s * c.model.wheel_radius_m;
        let w_limit = c.motor_speed_fraction * c.model.motor_speed_max_rad_s;
        let w1 = self.ratio[0] * libm::fabs(omega_v_rad_s);
        let a1 = self.available_nm(Gear::First, omega_v_rad_s);
        let a2 = self.available_nm(Gear::Second, omega_v_rad_s);
        let held = |decision| Wish { to: None, decision };
        let wanted = match (requested.filter(|g| *g != gear), gear) {
            (Some(to), _) => Some((to, Decision::Requested)),
            // Rolling back: never the weaker gear.
            (None, Gear::First) if v < -ROLLBACK_SPEED_M_S => {
                return held(Decision::HeldRollingBack);
            }
            // At the speed limit in gear 1, gear 2 only if it can hold the speed against the
            // resistance; otherwise the governor holds gear 1 at its top speed.
            (None, Gear::First)
                if w1 >= w_limit && a2 < KICKDOWN_GAIN * self.resistance_nm.max(0.0) =>
            {
                return held(Decision::HeldGearTwoTooWeak);
            }
            (None, Gear::First) if w1 >= w_limit => {
                Some((Gear::Second, Decision::UpshiftMotorSpeed))
            }
            (None, Gear::First)
                if v >= c.upshift_speed_m_s && demand_nm <= c.upshift_torque_fraction * a2 =>
            {
                Some((Gear::Second, Decision::UpshiftSpeed))
            }
            (None, Gear::Second) if v <= c.downshift_speed_m_s => {
                Some((Gear::First, Decision::DownshiftSpeed))
            }
            (None, Gear::Second)
                if demand_nm > c.kickdown_torque_fraction * a2
                    && a1 > KICKDOWN_GAIN * a2
                    && v < c.upshift_speed_m_s =>
            {
                Some((Gear::First, Decision::DownshiftKickdown))
            }
            _ => None,
        };
        match wanted {
            None => held(Decision::None),
            Some((Gear::First, _)) if w1 > w_limit => held(Decision::HeldOverspeed),
            Some(_) if t_s < self.t_free_s => held(Decision::HeldDwell),
            // Braking downhill, a shift would take the only brake away (a power shift needs
            // positive torque): the gear is held while the interruption would speed the
            // machine up by more than `BRAKE_SPEED_GAIN_MAX_M_S`.
            Some((to, _))
                if demand_nm <= 0.0
                    && -self.resistance_grade_percent() / 100.0
                        * c.model.gravity_m_s2
                        * self.interruption_s(omega_m_rad_s, omega_v_rad_s, to)
                        > BRAKE_SPEED_GAIN_MAX_M_S =>
            {
                held(Decision::HeldBrakingDownhill)
            }
            // Only what the driver asks for, or what the motor's speed limit forces, goes into a
            // gear that cannot carry the demand.
            Some((to, decision))
                if !matches!(decision, Decision::Requested | Decision::UpshiftMotorSpeed)
                    && !self.can_carry(to, omega_v_rad_s, demand_nm) =>
            {
                held(Decision::HeldTargetCannotCarry)
            }
            Some((to, decision)) => Wish {
                to: Some(to),
                decision,
            },
        }
    }

    /// Whether gear `to` can carry `demand_nm` at wheel speed `omega_v_rad_s`
    /// ([`crate::feasibility::of`] for staying in it); an unknown answer does not hold a shift.
    pub fn can_carry(&self, to: Gear, omega_v_rad_s: f64, demand_nm: f64) -> bool {
        let f = crate::feasibility::of(
            &self.cfg.model,
            omega_v_rad_s,
            crate::feasibility::Manoeuvre::Stay(to),
            demand_nm,
        );
        f.trackable || !f.is_known()
    }

    /// How long an interrupted shift into `to` would take the traction away at these speeds
    /// \[s\], on the safe side: both torque ramps, the clutch opening (`5 theta_c`), the
    /// synchronisation of the oncoming slip at 80 % of the motor's torque over its inertia, and
    /// the engagement (`Ω_e/Γ_e + theta_m`), times [`INTERRUPTION_MARGIN`].
    pub fn interruption_s(&self, omega_m_rad_s: f64, omega_v_rad_s: f64, to: Gear) -> f64 {
        use crate::interrupted::{ENGAGE_RATE_RAD_S2, ENGAGE_SLIP_RAD_S};
        let p = &self.cfg.model;
        let slip = libm::fabs(omega_m_rad_s - self.ratio[to.index()] * omega_v_rad_s);
        let w = libm::fabs(omega_m_rad_s);
        let t_max = if w * p.motor_torque_max_nm > p.motor_power_max_w {
            p.motor_power_max_w / w
        } else {
            p.motor_torque_max_nm
        };
        // The synchronisation runs at `SYNC_TORQUE_FRACTION` of the bound, less its tail.
        let sync = slip * p.j_m_kg_m2 / (0.8 * t_max);
        let fixed = 2.0 * self.ramp_s
            + 5.0 * p.theta_c1_s.max(p.theta_c2_s)
            + ENGAGE_SLIP_RAD_S / ENGAGE_RATE_RAD_S2
            + p.theta_m_s;
        INTERRUPTION_MARGIN * (fixed + sync)
    }

    /// The kind of a shift to `to` starting now, at motor speed `omega_m` and wheel speed
    /// `omega_v` with demand `demand_nm`.
    pub fn kind(
        &self,
        omega_m_rad_s: f64,
        omega_v_rad_s: f64,
        to: Gear,
        demand_nm: f64,
    ) -> (ShiftKind, KindReason) {
        let c = &self.cfg;
        match c.kind_rule {
            KindRule::Power => return (ShiftKind::Power, KindReason::Configured),
            KindRule::Interrupted => return (ShiftKind::Interrupted, KindReason::Configured),
            KindRule::Auto => {}
        }
        let v = libm::fabs(omega_v_rad_s * c.model.wheel_radius_m);
        let t_int = self.interruption_s(omega_m_rad_s, omega_v_rad_s, to);
        let g = self.resistance_grade_percent();
        if demand_nm <= 0.0 {
            (ShiftKind::Interrupted, KindReason::NoTraction)
        } else if self.resistance_samples == 0 {
            (ShiftKind::Power, KindReason::NoEstimate)
        } else if g >= c.power_grade_min_percent && v <= c.power_speed_max_m_s {
            (ShiftKind::Power, KindReason::UphillLowSpeed)
        } else if g > 0.0 && v - c.model.gravity_m_s2 * g / 100.0 * t_int < STOP_MARGIN_M_S {
            (ShiftKind::Power, KindReason::WouldStop)
        } else if g < c.power_grade_min_percent {
            (ShiftKind::Interrupted, KindReason::Flat)
        } else {
            (ShiftKind::Interrupted, KindReason::Fast)
        }
    }

    /// Updates the resistance estimate from a sample in drive in `gear` (engaged clutch
    /// stuck): `motor_nm` is the modelled motor torque, `accel_v` the estimated wheel
    /// acceleration.
    pub fn observe_drive(
        &mut self,
        t_s: f64,
        gear: Gear,
        motor_nm: f64,
        accel_v_rad_s2: f64,
        omega_v_rad_s: f64,
    ) {
        let p = &self.cfg.model;
        let r = self.ratio[gear.index()];
        // `K = eta R` forward, `R / eta` when the wheels drive the gearbox.
        let k = crate::limits::wheel_gain(p.eta, r, motor_nm, omega_v_rad_s);
        let t_v = k * motor_nm - (self.j_v + k * r * p.j_m_kg_m2) * accel_v_rad_s2;
        if !t_v.is_finite() {
            return;
        }
        // An expanding mean until the filter's own weight takes over, so that the first
        // samples do not linger for several time constants.
        self.resistance_samples = self.resistance_samples.saturating_add(1);
        let dt = t_s - self.resistance_t_s;
        if self.resistance_samples == 1 || dt > 0.0 {
            let a = (1.0 / self.resistance_samples as f64)
                .max(1.0 - libm::exp(-dt.max(0.0) / RESISTANCE_FILTER_S));
            self.resistance_nm += a * (t_v - self.resistance_nm);
        }
        self.resistance_t_s = t_s;
    }

    /// Estimated resistance as an equivalent grade \[%\].
    pub fn resistance_grade_percent(&self) -> f64 {
        100.0 * self.resistance_nm / self.weight_nm
    }

    /// Sets the interrupted shift's torque ramp time \[s\], which the kind rule's interruption
    /// estimate uses.
    pub fn set_ramp_s(&mut self, ramp_s: f64) {
        self.ramp_s = ramp_s;
    }

    /// A shift ended (or was aborted) at `t_s`: the dwell starts.
    pub fn shift_ended(&mut self, t_s: f64) {
        self.t_free_s = t_s + self.cfg.dwell_s;
    }

    /// The settings.
    pub fn config(&self) -> &ManagerConfig {
        &self.cfg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mgr() -> ShiftManager {
        ManagerConfig::new(MachineParams::wheel_loader_10t())
            .build(Gear::First)
            .unwrap()
    }
    const R: f64 = 0.615;

    #[test]
    fn upshift_waits_for_speed_and_for_gear_two_to_carry_the_demand() {
        let mut m = mgr();
        let v_up = m.config().upshift_speed_m_s;
        let w = |v: f64| v / R;
        assert_eq!(
            m.decide(
                0.0,
                Gear::First,
                57.7 * w(0.9 * v_up),
                w(0.9 * v_up),
                5e3,
                None
            )
            .to,
            None
        );
        let up = m.decide(
            0.0,
            Gear::First,
            57.7 * w(1.01 * v_up),
            w(1.01 * v_up),
            5e3,
            None,
        );
        assert_eq!(up.to, Some(Gear::Second));
        assert_eq!(up.decision, Decision::UpshiftSpeed);
        // Gear 2 is torque limited at eta R2 T_max = 0.9 * 23.14 * 1000 N m below its corner
        // speed: a demand of 20 kN m is above 80 % of that.
        assert_eq!(
            m.decide(
                0.0,
                Gear::First,
                57.7 * w(1.01 * v_up),
                w(1.01 * v_up),
                20e3,
                None
            )
            .to,
            None
        );
    }

    #[test]
    fn no_shift_into_a_gear_that_cannot_carry_the_demand_unless_asked() {
        // Gear 1's static capacity is its motor torque through the gear, eta R_1 T_max
        // (0.9 * 57.7 * 1000 N m, some 52 kN m), below the motor's power bound at this low
        // speed (eta P_max / w_v, some 60 kN m at 1.8 rad/s): a demand just above it cannot be
        // carried, one just below it can.
        let p = MachineParams::wheel_loader_10t();
        let limit = p.eta * p.total_ratio(Gear::First) * p.motor_torque_max_nm;
        let mut m = mgr();
        let w_v = 0.9 * m.config().downshift_speed_m_s / p.wheel_radius_m;
        let w_m = p.total_ratio(Gear::Second) * w_v;
        let wish = m.decide(0.0, Gear::Second, w_m, w_v, 1.01 * limit, None);
        assert_eq!(wish.to, None);
        assert_eq!(wish.decision, Decision::HeldTargetCannotCarry);
        let wish = m.decide(0.0, Gear::Second, w_m, w_v, 0.99 * limit, None);
        assert_eq!(wish.to, Some(Gear::First));
        assert_eq!(wish.decision, Decision::DownshiftSpeed);
        // The driver may still ask for it.
        let wish = m.decide(0.0, Gear::Second, w_m, w_v, 1.01 * limit, Some(Gear::First));
        assert_eq!(wish.to, Some(Gear::First));
        assert_eq!(wish.decision, Decision::Requested);
    }

    #[test]
    fn gear_one_near_the_speed_limit_forces_the_upshift() {
        let mut m = mgr();
        let p = MachineParams::wheel_loader_10t();
        let w_v = 0.91 * p.motor_speed_max_rad_s / p.total_ratio(Gear::First);
        let wish = m.decide(0.0, Gear::First, 400.0, w_v, 1e9, None);
        assert_eq!(wish.decision, Decision::UpshiftMotorSpeed);
    }

    #[test]
    fn a_downshift_that_would_overspeed_the_motor_is_held() {
        let mut m = mgr();
        let p = MachineParams::wheel_loader_10t();
        let w_v = 0.95 * p.motor_speed_max_rad_s / p.total_ratio(Gear::First);
        let wish = m.decide(0.0, Gear::Second, 400.0 / 2.49, w_v, 1e9, Some(Gear::First));
        assert_eq!(wish.to, None);
        assert_eq!(wish.decision, Decision::HeldOverspeed);
    }

    #[test]
    fn dwell_holds_the_next_shift() {
        let mut m = mgr();
        m.shift_ended(10.0);
        let w = 0.5 / R;
        let held = m.decide(11.0, Gear::Second, 20.0, w, 1e3, None);
        assert_eq!((held.to, held.decision), (None, Decision::HeldDwell));
        let down = m.decide(12.0, Gear::Second, 20.0, w, 1e3, None);
        assert_eq!(down.to, Some(Gear::First));
    }

    #[test]
    fn resistance_estimate_reads_a_known_grade() {
        // Stuck gear 1, steady speed: eta R1 T_m = T_v. A 10 % grade with f_r = 0.02:
        // T_v = m g r (sin a + f_r cos a).
        let p = MachineParams::wheel_loader_10t();
        let a = libm::atan(0.10);
        let t_v =
            p.mass_kg * p.gravity_m_s2 * p.wheel_radius_m * (libm::sin(a) + 0.02 * libm::cos(a));
        let mut m = mgr();
        let t_m = t_v / (p.eta * p.total_ratio(Gear::First));
        for k in 0..5000 {
            m.observe_drive(k as f64 * 1e-3, Gear::First, t_m, 0.0, 1.0);
        }
        let expected = 100.0 * (libm::sin(a) + 0.02 * libm::cos(a));
        assert!((m.resistance_grade_percent() - expected).abs() < 1e-9);
        // Accelerating on the flat: the inertia term is taken out.
        let mut m = mgr();
        let r = p.total_ratio(Gear::First);
        let accel = 0.5;
        let j = p.j_v_kg_m2() + p.eta * r * r * p.j_m_kg_m2;
        m.observe_drive(0.0, Gear::First, j * accel / (p.eta * r), accel, 1.0);
        assert!(m.resistance_grade_percent().abs() < 1e-9);
    }

    #[test]
    fn kind_rule_follows_the_paper() {
        let p = MachineParams::wheel_loader_10t();
        let grade_motor = |g: f64| {
            p.mass_kg * p.gravity_m_s2 * p.wheel_radius_m * g
                / 100.0
                / (p.eta * p.total_ratio(Gear::First))
        };
        let mut uphill = mgr();
        uphill.observe_drive(0.0, Gear::First, grade_motor(20.0), 0.0, 1.0);
        assert_eq!(
            uphill.kind(57.7 * 1.5 / R, 1.5 / R, Gear::Second, 10e3),
            (ShiftKind::Power, KindReason::UphillLowSpeed)
        );
        // At 4 m/s on 20 % an interrupted upshift (about 3 s without traction, most of it the
        // motor slowing by 224 rad/s) would still stop the machine: power.
        assert_eq!(
            uphill.kind(57.7 * 4.0 / R, 4.0 / R, Gear::Second, 10e3),
            (ShiftKind::Power, KindReason::WouldStop)
        );
        // On 10 % it loses about 3 m/s of its 4: interrupted, being above the low-speed band.
        let mut ten = mgr();
        ten.observe_drive(0.0, Gear::First, grade_motor(10.0), 0.0, 1.0);
        let t_int = ten.interruption_s(57.7 * 4.0 / R, 4.0 / R, Gear::Second);
        assert!(4.0 - 9.81 * 0.10 * t_int > STOP_MARGIN_M_S, "{t_int}");
        assert_eq!(
            ten.kind(57.7 * 4.0 / R, 4.0 / R, Gear::Second, 10e3),
            (ShiftKind::Interrupted, KindReason::Fast)
        );
        assert_eq!(
            uphill.kind(57.7 * 1.5 / R, 1.5 / R, Gear::Second, 0.0),
            (ShiftKind::Interrupted, KindReason::NoTraction)
        );
        let mut flat = mgr();
        flat.observe_drive(0.0, Gear::First, grade_motor(2.0), 0.0, 1.0);
        assert_eq!(
            flat.kind(57.7 * 2.0 / R, 2.0 / R, Gear::Second, 5e3),
            (ShiftKind::Interrupted, KindReason::Flat)
        );
        // 4 % at 0.5 m/s: an interruption of 1 s would lose 0.39 m/s.
        let mut slow = mgr();
        slow.observe_drive(0.0, Gear::First, grade_motor(4.0), 0.0, 1.0);
        assert_eq!(
            slow.kind(57.7 * 0.5 / R, 0.5 / R, Gear::Second, 5e3),
            (ShiftKind::Power, KindReason::WouldStop)
        );
    }

    #[test]
    fn rolling_back_or_braking_downhill_the_gear_is_held() {
        let p = MachineParams::wheel_loader_10t();
        let r1 = p.total_ratio(Gear::First);
        // Rolling back at 4.1 m/s in gear 1: the motor is at its speed limit, but the weaker
        // gear would only let it roll faster.
        let mut m = mgr();
        let w_v = -4.1 / R;
        let wish = m.decide(0.0, Gear::First, r1 * w_v, w_v, 10e3, None);
        assert_eq!((wish.to, wish.decision), (None, Decision::HeldRollingBack));
        // Braking (negative demand) at 1 m/s in gear 2 down a 20 % grade: an interrupted
        // downshift would take the braking away for about 2 s and add 9.81 * 0.2 * 2 = 4 m/s.
        let mut m = mgr();
        let brake = -p.mass_kg * p.gravity_m_s2 * p.wheel_radius_m * 0.2
            / (p.total_ratio(Gear::Second) / p.eta);
        m.observe_drive(0.0, Gear::Second, brake, 0.0, 1.0 / R);
        let w_v = 1.0 / R;
        let wish = m.decide(0.0, Gear::Second, 23.14 * w_v, w_v, -10e3, None);
        assert_eq!(
            (wish.to, wish.decision),
            (None, Decision::HeldBrakingDownhill)
        );
    }

    #[test]
    fn crossed_thresholds_are_refused_naming_the_field() {
        let mut c = ManagerConfig::new(MachineParams::wheel_loader_10t());
        c.downshift_speed_m_s = c.upshift_speed_m_s;
        let e = c.build(Gear::First).unwrap_err();
        assert!(format!("{e}").contains("downshift_speed_m_s"), "{e}");
    }
}
