//! No controller of the project beats the optimum on its own objective, on the shipped shifts:
//! the paper's controller (with the paper's engagement and with the landing), and the open-loop
//! baseline, each run by the simulator (their figures
//! come from these runs, whatever the controllers have become), against the optimum of the same
//! scenario at the same controller period (the optimum's commands are held over the same
//! samples as the controller's):
//!
//! * ISE: the minimum ISE with the lock-up step bounded by the controller's own |step| is at
//!   most the controller's ISE; so is the minimum ISE with the lock-up at the controller's own
//!   duration (to the grid);
//! * duration: the minimum time at the controller's own |step| and tracking RMS is at most the
//!   controller's duration; the optimal commands replayed through the simulator confirm it.
//!
//! The grid is 10 ms (the paper's controller is specified at 1 to 10 ms), so that the test
//! takes seconds; `docs/optimal.md` has the 1 ms figures.

use powershift_control::landing::Engagement;
use powershift_optimal::Bounds;
use powershift_optimal::problem::Problem;
use powershift_optimal::search::{min_ise, min_time};
use powershift_optimal::trajectory::replay;
use powershift_sim::recorder::NullRecorder;
use powershift_sim::scenario::ControllerKind;
use powershift_sim::shift::ShiftMetrics;
use std::path::Path;

const PERIOD: &str = "controller.period_s=0.01";

fn scenario(name: &str) -> powershift_sim::Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    powershift_sim::Scenario::load(&path, &[PERIOD.to_string()]).unwrap()
}

/// The shift metrics of `name` run by controller `kind` with the inertia phases' `engagement`.
fn run(name: &str, kind: ControllerKind, engagement: Engagement) -> ShiftMetrics {
    let mut sc = scenario(name);
    sc.controller.kind = kind;
    sc.controller.engagement = engagement;
    let s = powershift_sim::simulate(&sc, &mut NullRecorder).unwrap();
    let m = s.shift.unwrap();
    assert!(
        m.completed,
        "{name} [{}, {}]: {:?}",
        kind.name(),
        engagement.name(),
        m.incomplete_reason
    );
    m
}

#[test]
fn no_controller_beats_the_optimum_on_its_own_objective() {
    for name in ["upshift.toml", "downshift.toml"] {
        let sc = scenario(name);
        let p = Problem::new(&sc).unwrap();
        let runs: Vec<(String, ShiftMetrics)> = [
            (ControllerKind::Paper, Engagement::Paper),
            (ControllerKind::Paper, Engagement::Landing),
            (ControllerKind::OpenLoop, Engagement::Paper),
        ]
        .into_iter()
        .map(|(k, e)| {
            let label = match k {
                ControllerKind::Paper => format!("{}, engagement {}", k.name(), e.name()),
                _ => k.name().to_string(),
            };
            (label, run(name, k, e))
        })
        .collect();
        let step = |m: &ShiftMetrics| m.lockup_torque_step_nm.unwrap().abs().max(p.min_step_nm());
        // ISE: one solve at the smallest |step| of the controllers bounds them all (the least ISE
        // does not grow as the step bound loosens).
        let smallest = runs
            .iter()
            .map(|(_, m)| step(m))
            .fold(f64::INFINITY, f64::min);
        let bounds = Bounds {
            max_step_nm: smallest,
            max_error_rel: None,
        };
        let ise = min_ise(&p, &bounds, None).expect("a minimum-ISE shift");
        for (kind, m) in &runs {
            let label = format!("{name} [{kind}]");
            let duration = m.shift_duration_s.unwrap();
            eprintln!(
                "{label}: duration {duration:.3} s, |step| {:.1} N m, RMS {:.3} %, ISE {:.1}; minimum ISE {:.3} at {:.3} s",
                step(m),
                100.0 * m.tracking_rms_rel,
                m.tracking_ise_n2m2s,
                ise.solution.ise_n2m2s,
                p.t(ise.solution.plan.lockup()) - p.t0
            );
            assert!(
                ise.solution.ise_n2m2s <= m.tracking_ise_n2m2s,
                "{label}: minimum ISE {} above the controller's {}",
                ise.solution.ise_n2m2s,
                m.tracking_ise_n2m2s
            );
            // The minimum ISE at the controller's own duration and step.
            let own = Bounds {
                max_step_nm: step(m),
                max_error_rel: None,
            };
            let at =
                min_ise(&p, &own, Some(duration)).expect("a shift of the controller's duration");
            assert!(
                at.solution.ise_n2m2s <= m.tracking_ise_n2m2s,
                "{label}: minimum ISE at its duration {} above the controller's {}",
                at.solution.ise_n2m2s,
                m.tracking_ise_n2m2s
            );
            // Duration: the minimum time at the controller's own |step| and RMS.
            let t = min_time(&p, &own, m.tracking_rms_rel).expect("a minimum-time shift");
            let traj = p.trajectory(&t.solution);
            let t_min = traj.shift.shift_duration_s.unwrap();
            eprintln!("{label}: minimum time {t_min:.3} s at its |step| and RMS");
            assert!(
                t_min <= duration,
                "{label}: minimum time {t_min} above {duration}"
            );
            // The optimal commands, through the simulator, do as well.
            let (summary, _) = replay(&p, &traj).unwrap();
            let r = summary.shift.unwrap();
            assert!(r.completed, "{label}: the replay completes");
            assert!(
                r.shift_duration_s.unwrap() <= duration + 1e-6,
                "{label}: {r:?}"
            );
            assert!(
                r.lockup_torque_step_nm.unwrap().abs() <= step(m) + 0.1,
                "{label}: {r:?}"
            );
            assert!(
                r.tracking_rms_rel <= m.tracking_rms_rel + 1e-6,
                "{label}: {r:?}"
            );
        }
    }
}
