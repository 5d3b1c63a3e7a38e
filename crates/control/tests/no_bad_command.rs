//! Whatever it is fed, a controller's commands are finite and within the actuators' limits,
//! and implausible inputs are answered with a safe output and a reason.
use powershift_control::auto::AutoConfig;
use powershift_control::driver::DriverConfig;
use powershift_control::openloop::OpenLoopConfig;
use powershift_control::paper::PaperConfig;
use powershift_control::{Command, Controller, Demand, Gear, Measurement, Phase, Reason};
use powershift_plant::MachineParams;
use proptest::prelude::*;

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -500.0..500.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => -1e300..1e300f64,
        1 => Just(0.0),
    ]
}

fn is_fault_phase(p: Phase) -> bool {
    matches!(
        p,
        Phase::FaultLimp | Phase::FaultTorqueOff | Phase::FaultNeutral
    )
}

fn is_fault_reason(r: Reason) -> bool {
    matches!(
        r,
        Reason::FaultMotorSensor
            | Reason::FaultOutputSensor
            | Reason::FaultSpeedMismatch
            | Reason::FaultMotorResponse
            | Reason::FaultClutchHolds
    )
}

fn check(cmd: &Command, p: &MachineParams) {
    assert!(cmd.motor_torque_nm.is_finite());
    assert!(cmd.motor_torque_nm.abs() <= p.motor_torque_max_nm);
    for c in cmd.capacity_nm {
        assert!(c.is_finite() && (0.0..=p.clutch_capacity_max_nm).contains(&c));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    #[test]
    fn paper_controller_commands_stay_finite_and_bounded(
        steps in proptest::collection::vec((any_f64(), any_f64(), any_f64(), 0u8..3), 1..400)
    ) {
        let p = MachineParams::wheel_loader_10t();
        let mut c = PaperConfig::new(p, Gear::First, 1e-3).build().unwrap();
        for (k, (wm, wv, td, g)) in steps.iter().enumerate() {
            let m = Measurement { t_s: k as f64 * 1e-3, omega_m_rad_s: *wm, omega_v_rad_s: *wv };
            let d = Demand { drive_torque_nm: *td * 40.0, target_gear: Gear::from_number(*g as i64) };
            let (cmd, tel) = c.step(&m, &d);
            check(&cmd, &p);
            // Within the torque and power limits at the measured speed, when it is plausible
            // (after a fault the controller drives on the speed it substitutes).
            if tel.phase != Phase::Safe && c.fault().is_none() {
                let limit = powershift_control::limits::MotorLimits::of(&p).torque_max_at(*wm);
                prop_assert!(cmd.motor_torque_nm.abs() <= limit * (1.0 + 1e-12), "{} > {limit} at {wm}", cmd.motor_torque_nm);
            }
            // A reading that is not finite or beyond what the motor can reach latches a sensor
            // fault, and from then on every sample is a fault reaction that names it.
            if !(wm.is_finite() && wv.is_finite()) || (wm.abs() > 1e6 && wm.is_finite()) {
                prop_assert!(c.fault().is_some());
            }
            if c.fault().is_some() {
                prop_assert!(is_fault_phase(tel.phase), "{:?}", tel.phase);
                prop_assert!(is_fault_reason(tel.reason), "{:?}", tel.reason);
            }
        }
    }

    #[test]
    fn automatic_controller_commands_stay_finite_and_bounded(
        steps in proptest::collection::vec((any_f64(), any_f64(), any_f64(), 0u8..3), 1..400)
    ) {
        let p = MachineParams::wheel_loader_10t();
        let mut c = AutoConfig::new(PaperConfig::new(p, Gear::First, 1e-3)).build().unwrap();
        let mut driver = DriverConfig::new(p).build().unwrap();
        for (k, (wm, wv, td, g)) in steps.iter().enumerate() {
            let t = k as f64 * 1e-3;
            let m = Measurement { t_s: t, omega_m_rad_s: *wm, omega_v_rad_s: *wv };
            // The driver model on the same inputs: its demand is finite and within its bounds
            // whatever it reads.
            let demand = driver.step(t, td.abs() * 1e-2, *wv * p.wheel_radius_m, Some(*td));
            prop_assert!(demand.is_finite() && demand.abs() <= 0.9 * 57.71 * 1000.0);
            let d = Demand { drive_torque_nm: *td * 40.0, target_gear: Gear::from_number(*g as i64) };
            let (cmd, tel) = c.step(&m, &d);
            check(&cmd, &p);
            prop_assert!(tel.shift.resistance_grade_percent.is_finite());
            if !(wm.is_finite() && wv.is_finite()) {
                prop_assert!(is_fault_phase(tel.phase), "{:?}", tel.phase);
            }
        }
    }

    #[test]
    fn open_loop_commands_stay_finite_and_bounded(
        steps in proptest::collection::vec((any_f64(), any_f64(), any_f64(), 0u8..3), 1..400)
    ) {
        let p = MachineParams::wheel_loader_10t();
        let mut c = OpenLoopConfig::new(p, Gear::Second, 1e-3).build().unwrap();
        for (k, (wm, wv, td, g)) in steps.iter().enumerate() {
            let m = Measurement { t_s: k as f64 * 1e-3, omega_m_rad_s: *wm, omega_v_rad_s: *wv };
            let d = Demand { drive_torque_nm: *td * 40.0, target_gear: Gear::from_number(*g as i64) };
            let (cmd, _) = c.step(&m, &d);
            check(&cmd, &p);
        }
    }
}

#[test]
fn a_nan_motor_speed_before_the_handover_returns_to_the_off_going_gear_on_one_sensor() {
    let p = MachineParams::wheel_loader_10t();
    let mut c = PaperConfig::new(p, Gear::First, 1e-3).build().unwrap();
    let d = Demand {
        drive_torque_nm: 10_000.0,
        target_gear: Some(Gear::Second),
    };
    let speed = |t: f64| 3.25 + 0.9 * t;
    // The estimator settles on the steady motion first, as after power-up (the simulator's
    // pre-roll does the same): a shift requested before that is refused.
    let hold = Demand {
        target_gear: None,
        ..d
    };
    for k in -300..0 {
        let t = k as f64 * 1e-3;
        c.step(
            &Measurement {
                t_s: t,
                omega_m_rad_s: 57.7 * speed(t),
                omega_v_rad_s: speed(t),
            },
            &hold,
        );
    }
    for k in 0..50 {
        let t = k as f64 * 1e-3;
        let (_, tel) = c.step(
            &Measurement {
                t_s: t,
                omega_m_rad_s: 57.7 * speed(t),
                omega_v_rad_s: speed(t),
            },
            &d,
        );
        assert_ne!(tel.phase, Phase::Drive, "the upshift is under way at {t} s");
    }
    // Gear 1 must carry the demand: its clutch at least `T_d*/(eta R_1)`.
    let need = d.drive_torque_nm / (p.eta * p.total_ratio(Gear::First));
    let mut last_c1 = 0.0;
    for k in 50..200 {
        let t = k as f64 * 1e-3;
        let (cmd, tel) = c.step(
            &Measurement {
                t_s: t,
                omega_m_rad_s: f64::NAN,
                omega_v_rad_s: speed(t),
            },
            &d,
        );
        // Back in gear 1 and clutch 2 open; the shift request is not taken up again; the
        // motor tracks the demand through gear 1 on the substituted speed. Gear 1's clutch,
        // which the torque release had begun to let go and which does not slip (the speeds
        // are gear 1's), carries the demand and is raised to its clamp softly, as after a
        // shift's lock-up: never lowered, clamped once the soft clamp's time is over.
        assert_eq!(
            (tel.phase, tel.reason, tel.gear),
            (Phase::FaultLimp, Reason::FaultMotorSensor, Gear::First)
        );
        let c1 = cmd.capacity_nm[0];
        assert_eq!(cmd.capacity_nm[1], 0.0, "at {t} s");
        assert!(c1 >= need && c1 >= last_c1, "at {t} s: {c1} N m");
        if t >= 0.05 + powershift_control::paper::constants::CLAMP_SOFT_S + 1e-3 {
            assert_eq!(c1, p.clutch_capacity_max_nm, "at {t} s");
        }
        last_c1 = c1;
        assert!(cmd.motor_torque_nm.is_finite() && cmd.motor_torque_nm > 0.0);
    }
}
