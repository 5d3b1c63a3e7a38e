//! The task's jitter: a command acts a random time on `[0, jitter_s)` after its sample. A
//! motor torque step through the motor's first-order lag `θ_m` then lies, `t` after the sample,
//! between the lag's response to a punctual step, `1 - exp(-t/θ_m)`, and to one `jitter_s`
//! late, `1 - exp(-(t - jitter_s)/θ_m)`.
mod common;
use common::run_scripted;
use powershift_plant::ActuatorCommand;
use powershift_sim::Scenario;
use std::path::Path;

#[test]
fn a_jittered_motor_step_lies_between_the_punctual_and_the_latest_lag_responses() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
    let mut sc = Scenario::load(&p, &[]).unwrap();
    let jitter = 0.8 * sc.controller.period_s;
    sc.controller.jitter_s = jitter;
    let theta = sc.machine.theta_m_s;
    let (t_step, step) = (0.5, 100.0);
    let (_, rows) = run_scripted(&sc, |t| ActuatorCommand {
        motor_torque_nm: if t >= t_step - 1e-12 { step } else { 0.0 },
        capacity_nm: [sc.machine.clutch_capacity_max_nm, 0.0],
        brake_nm: 0.0,
    });
    let mut late_seen = false;
    for r in rows
        .iter()
        .filter(|r| r.t_s > t_step && r.t_s < t_step + 0.01)
    {
        let t = r.t_s - t_step;
        let punctual = step * (1.0 - (-t / theta).exp());
        let latest = step * (1.0 - (-(t - jitter) / theta).exp());
        let m = r.motor_torque_nm;
        assert!(
            m <= punctual + 1e-9 && m >= latest - 1e-9,
            "{t}: {m} not in [{latest}, {punctual}]"
        );
        late_seen |= m < punctual - 1e-6;
    }
    assert!(late_seen, "the jitter delayed the step");
    // Without jitter the step is the punctual response.
    sc.controller.jitter_s = 0.0;
    let (_, rows) = run_scripted(&sc, |t| ActuatorCommand {
        motor_torque_nm: if t >= t_step - 1e-12 { step } else { 0.0 },
        capacity_nm: [sc.machine.clutch_capacity_max_nm, 0.0],
        brake_nm: 0.0,
    });
    let r = rows.iter().find(|r| r.t_s > t_step).unwrap();
    let punctual = step * (1.0 - (-(r.t_s - t_step) / theta).exp());
    assert!((r.motor_torque_nm - punctual).abs() < 1e-9 * step);
}
