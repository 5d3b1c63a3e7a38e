//! The limp reaction: driving on in one gear after a fault (`paper/fault.rs`), with the lost
//! speed substituted from the other through that gear's ratio.
//!
//! *Found in gear* (the limp gear's clutch clamped): it stays clamped and the machine drives on
//! with the drive law of drive (the generator's `drive_motor_led`). With the motor's reading
//! lost, the clamped clutch is the only measure of the motor's speed (through the output's): it
//! is never opened.
//!
//! *Found in a shift* (the limp gear is the off-going one): the limp gear is engaged with the
//! laws of a shift's inertia phase, so that it never clamps a slipping clutch. While the motor
//! is ahead of the limp gear's speed, the limp gear's clutch slips forward and carries the
//! demand, `T_d = eta (R_L T_cL + R_o T_co) = T_d*`, completing what the other clutch, commanded
//! open, still transmits (the generator's `complement`); the motor brings the slip to zero with
//! the critically damped law toward `Ω0 = Ω_f + 2 theta_m Γ2,2`, held at the shift's minimum
//! torque while that law asks for less (the paper's fast phase), then, below `Ω_f`, with the
//! forced phase's slip-rate loop, which closes the slip at `Γ2,2`: the lock-up step is eq.
//! TorqueDrop at that rate. The clutch is bounded so that, with the motor torque the estimator
//! sees act (`T̂_m + J_m d̂_m`), the slip never closes faster than twice that law's rate (a motor
//! that does not follow, derated or slow, cannot make the clutch grab). Once the estimator has
//! the clutch stuck, it is raised to its clamp as after a shift's lock-up (the generator's
//! `clamp`), the motor carrying what the other clutch still takes. While the motor is behind
//! the limp gear's speed, that clutch, slipping backward, would brake the wheels: it is left
//! open, the other keeps what it has if it drives the wheels, and the motor approaches the
//! limp gear's speed from below with the downshift's first smooth law (toward `Ω2,1` at
//! `Γ2,1`). A braking demand is held at zero until the limp gear is engaged, as in a shift.
//!
//! *A clutch that holds* ([`Fault::ClutchHolds`]): the machine is in its gear whatever is
//! commanded. The motor carries what the other clutch takes while that one lets go, so that the
//! held clutch never brakes the wheels: with the limp gear `L` locked,
//! `J_m w_m' = T_m - T_cL - T_co` and `T_d = eta (R_L T_cL + R_o T_co)` give the motor torque
//! for the demand `T_d*`: `T_m = T_d*/(eta R_L) + J_m R_L a_v + T_co (1 - R_o/R_L)`, with `T_co`
//! the other clutch's modelled capacity in the direction of its slip. While the motor is
//! behind the limp gear's speed (the clutch would brake), that clutch is left open, the other
//! keeps what it has if it drives the wheels, and the motor catches up; the motor torque never
//! opposes the demand (the governor aside). If the motor cannot catch up and the other clutch
//! drags it to its own gear's speed, the limp continues in that gear.

use super::PaperController;
use super::constants as c;
use super::generator::{
    bound_shift_motor, clamp, command_for, complement, drive_motor_led, forced_rate_loop,
    slip_motor,
};
use super::sample::{Sample, sgn};
use super::state::{Engage, Forced, Limp, Reaction, State};
use crate::laws::critically_damped;
use crate::monitor::Fault;
use crate::{Command, Demand, Measurement, Telemetry};

impl Limp {
    /// At the start of the reaction; `hold_open`: the limp gear's clutch holds although the
    /// model has it open; `clamped`: it is clamped already (the fault was found in gear).
    pub const fn start(hold_open: bool, clamped: bool) -> Limp {
        Limp {
            engaging: !clamped,
            hold_open,
            engage: Engage::Fast,
        }
    }
}

/// What one sample of the limp comes to.
pub(super) enum Outcome {
    /// This command.
    Command(Command),
    /// Nothing left to drive on: the torque goes off in gear.
    TorqueOff,
}

/// One sample of the limp reaction.
pub(super) fn step(
    ctl: &mut PaperController,
    f: Fault,
    m: &Measurement,
    d: &Demand,
    tel: &mut Telemetry,
) -> Outcome {
    let State::Reaction(Reaction::Limp(mut l)) = ctl.state else {
        return Outcome::TorqueOff;
    };
    let out = drive(ctl, &mut l, f, m, d, tel);
    if let State::Reaction(Reaction::Limp(x)) = &mut ctl.state {
        *x = l;
    }
    out
}

/// Drive in the engaged gear on one sensor: the other speed follows from the clamped gear.
fn drive(
    ctl: &mut PaperController,
    l: &mut Limp,
    f: Fault,
    m: &Measurement,
    d: &Demand,
    tel: &mut Telemetry,
) -> Outcome {
    let r = ctl.k.ratio[ctl.gear.index()];
    let sub = match f {
        // The motor's reading is lost: it follows from the output through the clamped gear.
        Fault::MotorSensor => Measurement {
            omega_m_rad_s: r * m.omega_v_rad_s,
            ..*m
        },
        Fault::OutputSensor => Measurement {
            omega_v_rad_s: m.omega_m_rad_s / r,
            ..*m
        },
        // An actuator, or the motor's reading, does not respond as modelled: both readings are
        // kept (the governor must see a motor that runs away), and the limp gear is watched.
        _ => *m,
    };
    if f == Fault::Response && !l.engaging {
        // The limp gear's clutch must hold: if it slips beyond the cross-check's tolerance
        // (its capacity is gone), drive torque in it is no longer possible: take it off.
        let err = libm::fabs(m.omega_m_rad_s - r * m.omega_v_rad_s);
        if err > 3.0 * crate::monitor::cross_tol(m.omega_m_rad_s) {
            return Outcome::TorqueOff;
        }
    }
    // The reading the limp drives on must stay plausible too (the monitor's check of the
    // surviving reading): a second sensor lost leaves nothing to drive on, and the torque goes
    // off in gear.
    // The motion it is checked against is the model's, not the estimator's: the estimator is
    // corrected by that very reading, and a frozen one would freeze it too.
    let (a_m, a_v) = model_accel(ctl, l, &sub);
    let lost = match f {
        Fault::MotorSensor => {
            ctl.monitor
                .survivor_lost(m.t_s, m.omega_m_rad_s, m.omega_v_rad_s, a_v, r)
        }
        Fault::OutputSensor => {
            ctl.monitor
                .survivor_lost(m.t_s, m.omega_m_rad_s, m.omega_v_rad_s, a_m, 1.0)
        }
        _ => false,
    };
    if !sub.is_finite() || lost {
        return Outcome::TorqueOff;
    }
    if !d.drive_torque_nm.is_finite() {
        let mut caps = [0.0; 2];
        caps[ctl.gear.index()] = ctl.k.clamp_nm;
        return Outcome::Command(Command {
            motor_torque_nm: 0.0,
            capacity_nm: caps,
            brake_nm: 0.0,
        });
    }
    // With the brake's lead ([`crate::brake::BrakeModel`]), as in drive.
    let a_v = ctl.law_accel(m.t_s);
    let other = ctl.gear.other().index();
    tel.demand_tracked_nm = d.drive_torque_nm;
    // On a clutch that holds the limp stays with its own law: it never commands that clutch
    // closed, only what it must carry (a motor far slower than modelled looks the same at
    // first, and must not brake the wheels through it).
    if matches!(f, Fault::ClutchHolds(_)) {
        // Engaging until the other clutch has let go and the motor has reached the limp gear's
        // speed. The slip is the estimator's, which carries a lost reading on the model.
        let slip_l = ctl.now.slip_rad_s[ctl.gear.index()];
        l.engaging = ctl.act.capacity_nm(other, m.t_s) > crate::interrupted::OPEN_NM
            || (l.engaging && libm::fabs(slip_l) > crate::monitor::CROSS_TOL_RAD_S);
        return Outcome::Command(holding(ctl, l, &sub, d.drive_torque_nm, a_v));
    }
    if l.engaging {
        let cmd = engage(ctl, l, &sub, d.drive_torque_nm, a_v);
        tel.demand_tracked_nm = d.drive_torque_nm.max(0.0);
        return Outcome::Command(cmd);
    }
    // The drive law of drive on the estimate, the limp gear's clutch clamped.
    let k = &ctl.k;
    let s = Sample::new(
        k,
        &ctl.act,
        m.t_s,
        &ctl.now,
        ctl.est.stuck(),
        ctl.trusted_motor(m),
        a_v,
        k.ratio[ctl.gear.index()],
    );
    let mut caps = [0.0; 2];
    caps[ctl.gear.index()] = k.clamp_nm;
    Outcome::Command(Command {
        motor_torque_nm: drive_motor_led(k, &s, ctl.gear, d.drive_torque_nm),
        capacity_nm: caps,
        brake_nm: 0.0,
    })
}

/// The motor's and the wheels' accelerations the actuator model predicts \[rad/s²\], for the
/// check of the surviving reading: with the limp gear's clutch clamped,
/// `(J_v + eta J_m R²) a_v = eta R T_m - T_L`, `w_m' = R a_v`; while it engages, each clutch at
/// its modelled capacity in the direction of its slip (`m`, the substituted readings),
/// `J_m w_m' = T_m - T_c1 - T_c2`, `J_v a_v = eta (R_1 T_c1 + R_2 T_c2) - T_L`. The road load
/// `T_L` is the estimator's when the fault latched ([`PaperController::fault_load_nm`]): the
/// road does not change in the time the check takes, and the estimate after it may have taken
/// the lost motion for load.
fn model_accel(ctl: &PaperController, l: &Limp, m: &Measurement) -> (f64, f64) {
    let k = &ctl.k;
    let load = ctl.fault_load_nm.unwrap_or(ctl.now.load_nm);
    let t_m = ctl.act.motor_nm(m.t_s);
    if !l.engaging {
        let r = k.ratio[ctl.gear.index()];
        let a_v = (k.eta * r * t_m - load) / (k.j_v + k.eta * k.j_m * r * r);
        return (r * a_v, a_v);
    }
    let t_c = ctl.act.slipping_torques_nm(m, k.ratio, [1.0; 2]);
    let a_m = (t_m - t_c[0] - t_c[1]) / k.j_m;
    let a_v = (k.eta * (k.ratio[0] * t_c[0] + k.ratio[1] * t_c[1]) - load) / k.j_v;
    (a_m, a_v)
}

/// The limp reaction on a clutch that holds, while the other clutch still lets go (module
/// doc): that clutch open, the motor carrying what it still takes, the limp gear's clutch given
/// what it must carry once the motor is at its speed, and nothing while the motor is behind it.
fn holding(
    ctl: &mut PaperController,
    limp: &mut Limp,
    m: &Measurement,
    drive_nm: f64,
    a_v: f64,
) -> Command {
    let k = ctl.k;
    let k = &k;
    let (l, o) = (ctl.gear.index(), ctl.gear.other().index());
    let (r, r_o) = (k.ratio[l], k.ratio[o]);
    let s = Sample::new(
        k,
        &ctl.act,
        m.t_s,
        &ctl.now,
        ctl.est.stuck(),
        ctl.trusted_motor(m),
        a_v,
        r,
    );
    let c_o = ctl.act.capacity_nm(o, m.t_s);
    let t_co = if s.slip[o] < 0.0 { -c_o } else { c_o };
    let gain = crate::limits::wheel_gain(k.eta, r, drive_nm, m.omega_v_rad_s);
    // The limp gear's clutch torque with it locked, `(T_d*/eta - R_o T_co)/R_L` (the gain
    // `eta R_L`, or `R_L/eta` braking, includes the ratio).
    let t_cl = drive_nm / gain - r_o / r * t_co;
    let dir = if drive_nm < 0.0 { -1.0 } else { 1.0 };
    let tol = crate::monitor::cross_tol(m.omega_m_rad_s);
    let ahead = s.slip[l] * dir;
    if libm::fabs(s.slip[l]) > crate::monitor::CROSS_TOL_RAD_S {
        // The limp gear's clutch does not hold (any more): it is engaged like any other.
        limp.hold_open = false;
    }
    let hold_open = limp.hold_open;
    let mut caps = [0.0; 2];
    let motor = if ahead < -BEHIND_MARGIN_RAD_S {
        // Behind the limp gear, its clutch would brake the wheels: it stays open (a stuck one
        // brakes with what it holds) and the motor catches up with all it has. The other
        // clutch keeps what it has while it drives the wheels, which it does against that
        // braking; it is let go once the motor has caught up.
        if t_co * dir > 0.0 {
            caps[o] = c_o;
        }
        dir * f64::INFINITY
    } else {
        if !hold_open {
            // Held (the estimator has it stuck), a margin keeps it held; slipping ahead it
            // transmits its capacity at its gain, so it gets what the demand needs and no
            // more (with the margin, a derated motor's limp on a clutch that was not stuck
            // gave the wheels 1.3 times the demand for 0.24 s while the motor came down).
            let held = ctl.est.stuck().is_some_and(|x| x.gear == ctl.gear);
            caps[l] = if !held && ahead > 0.0 {
                libm::fabs(t_cl) / s.gain[l].max(1.0)
            } else {
                1.2 * libm::fabs(t_cl) + OPEN_MARGIN_NM
            }
            .min(k.clamp_nm);
        }
        // While the other clutch still lets go, the motor's inertia is fed forward only where
        // the wheels speed up: a deceleration may then be the braking of the two clutches
        // against each other, which less motor torque would deepen.
        let a_fed = if c_o > crate::interrupted::OPEN_NM {
            (a_v * dir).max(0.0) * dir
        } else {
            a_v
        };
        let target = t_cl + t_co + k.j_m * r * a_fed;
        // Once the other clutch has let go, the drive law's lead over the motor's lag, as in
        // drive (the generator's `drive_motor_led`).
        let law = if c_o > crate::interrupted::OPEN_NM {
            target
        } else {
            target + c::DRIVE_LEAD_GAIN * (target - s.motor_nm)
        };
        if ahead > tol {
            // Ahead: the clutch drives while the motor comes down to its speed.
            law - k.j_m * s.slip[l] / (2.0 * k.theta_m)
        } else {
            law
        }
    };
    // Never against the demand (the governor's braking aside).
    let (lo, hi) = if dir > 0.0 {
        (0.0_f64.min(s.motor_max_nm), s.motor_max_nm)
    } else {
        (s.motor_min_nm, 0.0_f64.max(s.motor_min_nm))
    };
    Command {
        motor_torque_nm: motor.max(lo).min(hi),
        capacity_nm: caps,
        brake_nm: 0.0,
    }
}

/// One sample of the limp gear's engagement after a fault in a shift (module doc): the inertia
/// phase's laws toward the limp gear, then the clamp.
fn engage(
    ctl: &mut PaperController,
    limp: &mut Limp,
    m: &Measurement,
    drive_nm: f64,
    a_v: f64,
) -> Command {
    let k = ctl.k;
    let k = &k;
    let act = ctl.act;
    let (lg, og) = (ctl.gear, ctl.gear.other());
    let (l, o) = (lg.index(), og.index());
    let (r, r_o) = (k.ratio[l], k.ratio[o]);
    let s = Sample::new(
        k,
        &act,
        m.t_s,
        &ctl.now,
        ctl.est.stuck(),
        ctl.trusted_motor(m),
        a_v,
        r,
    );
    // Forward torque only until the limp gear is engaged, as in a shift.
    let tracked = drive_nm.max(0.0);
    let c_o = s.capacity[o];
    // The other clutch's torque on the motor, in the direction of its slip.
    let t_co = sgn(s.slip[o]) * s.gain[o] * c_o;
    let s_l = s.slip[l];
    // The motor at the limp gear's speed and staying there, within the forced phase's slip
    // and rate (its clutch holds more than the model has it carry, stuck, say, or the slip
    // closed as the fault was found): it is engaged, whether or not the estimator's model can
    // have it stuck; the soft clamp as after a shift's lock-up, its step at most eq.
    // TorqueDrop at `Γ2,2`. (Left in the fast phase, the motor was held at the shift's minimum
    // torque while the held clutch dragged the machine to a stop.)
    let at_speed = libm::fabs(s_l) <= c::FORCED_SLIP_RAD_S
        && libm::fabs(s.slip_rate[l]) <= libm::fabs(k.gamma_22);
    if (s.stuck[l] || at_speed) && !matches!(limp.engage, Engage::Clamp(_)) {
        limp.engage = Engage::Clamp(m.t_s);
    }
    let mut caps = [0.0; 2];
    let motor = match limp.engage {
        Engage::Clamp(t0) => {
            caps[l] = clamp(k, &s, lg, tracked, m.t_s - t0);
            let open = c_o <= crate::interrupted::OPEN_NM;
            if open && s.capacity[l] >= c::CLAMP_DONE_FRACTION * k.clamp_nm {
                limp.engaging = false;
            }
            // The motor carries the limp gear's share of the demand and what the other clutch
            // still takes (module doc); its inertia is fed forward only where the wheels speed
            // up while the other lets go (a deceleration may then be the two clutches' braking,
            // which less motor torque would deepen).
            let gain = crate::limits::wheel_gain(k.eta, r, tracked, m.omega_v_rad_s);
            let t_cl = tracked / gain - r_o / r * t_co;
            let a_fed = if open { s.accel_v } else { s.accel_v.max(0.0) };
            let target = t_cl + t_co + k.j_m * (r * a_fed - s.motor_dist);
            let law = if open {
                target + c::DRIVE_LEAD_GAIN * (target - s.motor_nm)
            } else {
                target
            };
            law.clamp(0.0_f64.min(s.motor_max_nm), s.motor_max_nm)
        }
        _ if s_l < -crate::monitor::CROSS_TOL_RAD_S
            && libm::fabs(s.slip[o]) <= crate::monitor::CROSS_TOL_RAD_S =>
        {
            // The motor could not catch up, and the other clutch has dragged it to its own
            // gear: the machine is in that gear, and the limp continues in it (once: its slip
            // is then out of the band, the other's in it).
            ctl.gear = og;
            limp.engage = Engage::Fast;
            return engage(ctl, limp, m, drive_nm, a_v);
        }
        _ if s_l < -BEHIND_MARGIN_RAD_S => {
            // Behind: the limp gear's clutch stays open; the other keeps what it has while it
            // drives the wheels; the motor comes up to the limp gear's speed.
            if t_co > 0.0 {
                caps[o] = c_o;
            }
            limp.engage = Engage::Fast;
            let u = critically_damped(k.theta_m, s_l, k.omega0_first);
            bound_shift_motor(&s, slip_motor(k, &act, &s, lg, u, caps))
        }
        _ => {
            let two_theta = 2.0 * k.theta_m;
            if matches!(limp.engage, Engage::Fast)
                && s_l + two_theta * s.slip_rate[l] <= k.omega0_second
            {
                limp.engage = Engage::Smooth;
            }
            if matches!(limp.engage, Engage::Fast | Engage::Smooth) && s_l <= c::FORCED_SLIP_RAD_S {
                limp.engage = Engage::Forced(Forced::default());
            }
            caps = complement(k, &act, &s, og, 0.0, tracked);
            let u = match &mut limp.engage {
                Engage::Forced(f) => Some(forced_rate_loop(k, &s, lg, f)),
                Engage::Smooth => Some(critically_damped(k.theta_m, s_l, k.omega0_second)),
                _ => None,
            };
            // Never faster than twice the law's rate at this slip (`Γ2,2` at zero), with the
            // motor torque the estimator sees act: a motor that does not follow its command
            // cannot make the clutch grab.
            let rate_min =
                ENGAGE_RATE_FACTOR * ((k.omega0_second - s_l) / two_theta).min(k.gamma_22);
            let acting = s.motor_nm + k.j_m * s.motor_dist;
            let most = acting - t_co - k.j_m * (r * s.accel_v + rate_min);
            caps[l] = caps[l].min(command_for(k, &act, &s, lg, most.max(0.0)));
            match u {
                Some(u) => bound_shift_motor(&s, slip_motor(k, &act, &s, lg, u, caps)),
                None => bound_shift_motor(&s, c::SHIFT_MOTOR_TORQUE_MIN_NM),
            }
        }
    };
    Command {
        motor_torque_nm: motor,
        capacity_nm: caps,
        brake_nm: 0.0,
    }
}

/// The limp's engagement lets the slip close no faster than this multiple of its law's rate
/// (the critically damped approach's, `Γ2,2` through zero) \[-\]: the lock-up step is at
/// most eq. TorqueDrop at twice `Γ2,2`, whatever the motor does.
const ENGAGE_RATE_FACTOR: f64 = 2.0;

/// How far behind its limp gear the motor may be before that gear's clutch is taken to brake:
/// it is left open, the other held, and the motor catches up \[rad/s\]. Once the limp clutch
/// is locked, letting the other go only raises the drive torque, `eta (R_L T_m - (R_L - R_o)
/// T_co)`; while it slips behind, at what it holds, the other is what drives. The margin is
/// above the speed readings' noise.
const BEHIND_MARGIN_RAD_S: f64 = 0.25;

/// What the limp gear's clutch is given on top of the torque it must carry while the other
/// lets go \[N·m\]: enough to stay locked through the model's error.
const OPEN_MARGIN_NM: f64 = 20.0;
