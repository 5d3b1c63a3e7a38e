//! The monitor's checks against hand-made readings.

use super::*;

fn mon() -> Monitor {
    Monitor::new(&MachineParams::wheel_loader_10t())
}

#[test]
fn a_physically_possible_motion_passes() {
    // The motor at its fastest: full torque and both clutches pulling, 1 kHz.
    let p = MachineParams::wheel_loader_10t();
    let a_m = (p.motor_torque_max_nm + 2.0 * p.clutch_capacity_max_nm) / p.j_m_kg_m2;
    let mut m = mon();
    for k in 0..100 {
        let t = k as f64 * 1e-3;
        assert_eq!(m.check(t, 100.0 + a_m * t, 2.0, None), None, "k = {k}");
    }
}

#[test]
fn a_dropout_names_its_sensor() {
    let mut m = mon();
    m.check(0.0, 150.0, 2.6, None);
    assert_eq!(m.check(0.001, 150.1, 0.0, None), Some(Fault::OutputSensor));
    let mut m = mon();
    m.check(0.0, 150.0, 2.6, None);
    assert_eq!(
        m.check(0.001, f64::NAN, 2.6, None),
        Some(Fault::MotorSensor)
    );
    // Latched.
    assert_eq!(m.check(0.002, 150.0, 2.6, None), Some(Fault::MotorSensor));
}

#[test]
fn a_stuck_sensor_shows_in_the_cross_check_after_its_hold_time() {
    let p = MachineParams::wheel_loader_10t();
    let r1 = p.total_ratio(Gear::First);
    let mut m = mon();
    let mut latched_at = None;
    // The output speed rises at 1 rad/s^2; its sensor is stuck near 2.0 rad/s (it flickers
    // in its last digits: a reading frozen to the bit is the frozen-reading check's, found
    // earlier, as the output sensor).
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        let wv = 2.0 + 1.0 * t;
        let stuck = 2.0 + 1e-12 * (k % 2) as f64;
        if m.check(t, r1 * wv, stuck, Some(Gear::First)).is_some() {
            latched_at = Some(t);
            break;
        }
    }
    // |w_m - R1 * 2.0| = R1 t exceeds max(3, 0.03 w_m) at t = 3/R1 + ..., then 30 ms.
    let t = latched_at.expect("the stuck sensor is caught");
    let w = |t: f64| r1 * (2.0 + t);
    let first = (0..2000)
        .map(|k| k as f64 * 1e-3)
        .find(|&t| r1 * t > CROSS_TOL_RAD_S.max(CROSS_TOL_REL * w(t)))
        .unwrap();
    assert!(
        (t - (first + CROSS_HOLD_S)).abs() < 1.5e-3,
        "{t} vs {first}"
    );
}

/// Feeds `n` samples at 1 kHz of a shift in which the model predicts the motor to leave
/// gear 1's speed at `predicted` rad/s² (clutch 1 released), while the measured motor
/// speed does `measured(t)` and the wheels turn at a constant 3.5 rad/s; returns the fault
/// and when.
fn release_case(predicted: f64, measured: impl Fn(f64) -> f64, n: usize) -> Option<(Fault, f64)> {
    let p = MachineParams::wheel_loader_10t();
    let r1 = p.total_ratio(Gear::First);
    let mut m = mon();
    let model = ResponseModel {
        motor_accel_sd_rad_s2: 0.0,
        motor_accel_rad_s2: predicted,
        open: [true, false],
        frozen_only: false,
    };
    for k in 0..n {
        let t = k as f64 * 1e-3;
        let w_v = 3.5 + 1e-4 * t;
        let w_m = measured(t) + r1 * w_v;
        // As the controllers call them: the response checks, then the others.
        let f = m
            .check_response(t, w_m, w_v, Some(model))
            .or(m.check(t, w_m, w_v, None));
        if let Some(f) = f {
            return Some((f, t));
        }
    }
    None
}

#[test]
fn a_released_clutch_that_holds_is_found_within_the_time_the_prediction_needs() {
    // Predicted: the motor's slip leaves at 300 rad/s²; measured: it stays at gear 1's
    // speed. The predicted slip passes twice the 3 rad/s band after 6/300 = 20 ms, and the
    // fault needs the sustain time more.
    let (f, t) = release_case(-300.0, |_| 0.0, 500).unwrap();
    assert_eq!(f, Fault::ClutchHolds(Gear::First));
    let expected = HOLD_TOL_FACTOR * CROSS_TOL_RAD_S / 300.0 + HOLD_SUSTAIN_S;
    assert!((t - expected).abs() <= 2e-3, "{t} vs {expected}");
}

#[test]
fn a_motor_that_moves_slower_than_modelled_is_no_hold() {
    // Half the predicted acceleration (a 50 % model error): the measured slip leaves the
    // band before the prediction has been out of twice the band for the sustain time.
    assert_eq!(release_case(-300.0, |t| -150.0 * t, 500), None);
}

#[test]
fn a_frozen_motor_reading_is_a_stuck_sensor_not_a_clutch_that_holds() {
    let p = MachineParams::wheel_loader_10t();
    let r1 = p.total_ratio(Gear::First);
    let w0 = r1 * 3.5;
    let mut m = mon();
    let model = ResponseModel {
        motor_accel_sd_rad_s2: 0.0,
        motor_accel_rad_s2: -300.0,
        open: [true, false],
        frozen_only: false,
    };
    let mut found = None;
    for k in 0..500 {
        let t = k as f64 * 1e-3;
        let w_v = 3.5 + 0.01 * t;
        let f = m
            .check_response(t, w0, w_v, Some(model))
            .or(m.check(t, w0, w_v, None));
        if let Some(f) = f {
            found = Some((f, t));
            break;
        }
    }
    // Found as the motor's sensor by the frozen-reading check once the model has the motor
    // move by twice the cross-check's tolerance (6 rad/s at 300 rad/s²: 20 ms), before the
    // release check's sustain and the response check's first window have ended.
    let (f, t) = found.unwrap();
    assert_eq!(f, Fault::MotorSensor);
    let expected = 2.0 * CROSS_TOL_RAD_S / 300.0;
    assert!((t - expected).abs() <= 2e-3, "{t} vs {expected}");
}

#[test]
fn a_frozen_motor_reading_in_gear_is_found_once_the_gear_has_moved_and_not_at_rest() {
    let p = MachineParams::wheel_loader_10t();
    let r1 = p.total_ratio(Gear::First);
    // The wheels speed up at 0.5 rad/s² while the motor's reading stays put: the gear's
    // speed has moved 3 rad/s after 3 / (0.5 R_1) s.
    let mut m = mon();
    let mut found = None;
    for k in 0..1000 {
        let t = k as f64 * 1e-3;
        let w_v = 3.0 + 0.5 * t;
        if let Some(f) = m.check(t, r1 * 3.0, w_v, Some(Gear::First)) {
            found = Some((f, t));
            break;
        }
    }
    let (f, t) = found.unwrap();
    assert_eq!(f, Fault::MotorSensor);
    let expected = CROSS_TOL_RAD_S / (0.5 * r1);
    assert!((t - expected).abs() <= 2e-3, "{t} vs {expected}");
    // The output's reading frozen while the motor speeds up at 50 rad/s²: found once the
    // motor has moved 3 rad/s, 60 ms.
    let mut m = mon();
    let mut found = None;
    for k in 0..1000 {
        let t = k as f64 * 1e-3;
        if let Some(f) = m.check(t, r1 * 3.0 + 50.0 * t, 3.0, Some(Gear::First)) {
            found = Some((f, t));
            break;
        }
    }
    let (f, t) = found.unwrap();
    assert_eq!(f, Fault::OutputSensor);
    assert!((t - CROSS_TOL_RAD_S / 50.0).abs() <= 2e-3, "{t}");
    // At rest nothing moves, and an unchanged reading is no fault.
    let mut m = mon();
    for k in 0..1000 {
        let t = k as f64 * 1e-3;
        assert_eq!(m.check(t, 0.0, 0.0, Some(Gear::First)), None);
    }
}
