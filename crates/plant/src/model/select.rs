//! Mode selection at an event: the consistent stick/slip state of the three contacts.
//!
//! A contact whose relative speed is zero (or has just crossed zero) may stick, or slip either
//! way; a contact away from zero slips in the direction of its speed. Every combination is
//! checked against the complementarity conditions of Coulomb friction:
//!
//! * a stuck clutch carries at most its static capacity, `|T_ck| <= peak · c_k`;
//! * a held vehicle needs a reaction of at most the full rolling resistance plus the service
//!   brake's capacity;
//! * a contact that starts to slip from zero must accelerate in its slip direction;
//! * the final drive's efficiency (`eta` forward, `1/eta` backward) matches the direction
//!   in which power really flows through it.
//!
//! The first consistent combination with the most sticking contacts wins. At `s = 0` with
//! `peak = 1` this is exactly the Filippov rule of the notes: `|T_stuck| <= c` holds if and only
//! if the slipping dynamics on both sides of `s = 0` point back toward zero. Torque bounds carry
//! a tolerance of `1e-9` relative ([`crate::dynamics::with_tolerance`]), so that a clutch
//! commanded to exactly the torque it must carry does not chatter on rounding.

use super::{IDX_OMEGA_G, IDX_OMEGA_M, IDX_OMEGA_V, Plant, State, ZERO_SPEED_TOL_RAD_S};
use crate::dynamics::{Inputs, Solution, TORQUE_TOL_ABS_NM, with_tolerance};
use crate::modes::{ClutchMode, Dir, Modes, VehicleMode};

/// Returns the new mode and projects `x` onto the constraints of contacts found at zero.
pub(super) fn select(plant: &Plant, t_s: f64, x: &mut State) -> Modes {
    let old = plant.modes();
    let d = *plant.driveline();

    // Which contacts are at zero relative speed. A slipping contact whose indicator has gone
    // negative by less than the tolerance has reached its zero crossing and is projected onto
    // it; by more than that (only at start-up) it simply slips the other way.
    let near_zero =
        |v: f64, dir: Dir| dir.sign() * v <= 0.0 && libm::fabs(v) <= ZERO_SPEED_TOL_RAD_S;
    let mut zero_v = match old.vehicle {
        VehicleMode::Held => true,
        VehicleMode::Rolling(dir) => x[IDX_OMEGA_V] == 0.0 || near_zero(x[IDX_OMEGA_V], dir),
    };
    let mut zero_c = [false; 2];
    for k in 0..2 {
        let s = plant.slip(x, k);
        zero_c[k] = match old.clutch[k] {
            ClutchMode::Stuck => true,
            ClutchMode::Slipping(dir) => s == 0.0 || near_zero(s, dir),
        };
    }
    // Compliant: whether the gear side is at rest, or has just crossed zero (the flow
    // indicator's event), so that the final drive's mesh may hold it.
    let w_g = x[IDX_OMEGA_G];
    let zero_g = plant.is_compliant()
        && (old.gear_held || w_g == 0.0 || libm::fabs(w_g) <= ZERO_SPEED_TOL_RAD_S);
    if plant.is_compliant() {
        // Behind a compliant shaft the clutches' outputs turn with the gear side, not the
        // wheels: both slips zero means w_g = 0 (R_1 != R_2), and a stuck clutch ties the
        // motor to w_g.
        if zero_v {
            x[IDX_OMEGA_V] = 0.0;
        }
        if zero_c[0] && zero_c[1] {
            x[IDX_OMEGA_G] = 0.0;
            x[IDX_OMEGA_M] = 0.0;
        } else {
            for k in 0..2 {
                if zero_c[k] {
                    x[IDX_OMEGA_M] = d.ratio[k] * x[IDX_OMEGA_G];
                }
            }
            // With the gear side stopped, a clutch at zero slip means a stopped motor, and
            // then both slips are zero.
            if x[IDX_OMEGA_G] == 0.0 && (zero_c[0] || zero_c[1]) {
                x[IDX_OMEGA_M] = 0.0;
                zero_c = [true; 2];
            }
        }
    } else if zero_c[0] && zero_c[1] {
        // Both slips zero means w_v = 0 since R_1 != R_2.
        zero_v = true;
    }
    if plant.is_compliant() {
        // Projected above.
    } else if zero_v {
        x[IDX_OMEGA_V] = 0.0;
        // With the wheels stopped, a clutch at zero slip means a stopped motor.
        if zero_c[0] || zero_c[1] {
            x[IDX_OMEGA_M] = 0.0;
        }
        // Re-derive: with w_v = 0 both slips equal w_m.
        for (k, z) in zero_c.iter_mut().enumerate() {
            *z = *z || plant.slip(x, k) == 0.0;
        }
    } else {
        for k in 0..2 {
            if zero_c[k] {
                x[IDX_OMEGA_M] = d.ratio[k] * x[IDX_OMEGA_V];
            }
        }
    }

    let inp = plant.inputs(t_s, x);
    // An open clutch (no capacity) cannot stick: it would carry zero torque by accident of
    // the equations, and leave a spurious break-away behind when anything moves.
    let can_stick = |k: usize| d.peak * inp.capacity_nm[k] > TORQUE_TOL_ABS_NM;
    let clutch_opts = |k: usize| -> ([ClutchMode; 3], usize) {
        if zero_c[k] && !can_stick(k) {
            (
                [
                    ClutchMode::Slipping(Dir::Pos),
                    ClutchMode::Slipping(Dir::Neg),
                    ClutchMode::Slipping(Dir::Neg),
                ],
                2,
            )
        } else if zero_c[k] {
            (
                [
                    ClutchMode::Stuck,
                    ClutchMode::Slipping(Dir::Pos),
                    ClutchMode::Slipping(Dir::Neg),
                ],
                3,
            )
        } else {
            let dir = Dir::of(plant.slip(x, k));
            ([ClutchMode::Slipping(dir); 3], 1)
        }
    };
    let vehicle_opts: ([VehicleMode; 3], usize) = if zero_v {
        (
            [
                VehicleMode::Held,
                VehicleMode::Rolling(Dir::Pos),
                VehicleMode::Rolling(Dir::Neg),
            ],
            3,
        )
    } else {
        ([VehicleMode::Rolling(Dir::of(x[IDX_OMEGA_V])); 3], 1)
    };
    let (c1, n1) = clutch_opts(0);
    let (c2, n2) = clutch_opts(1);
    let (vv, nv) = vehicle_opts;

    // The flow direction keeps its present value when that is consistent.
    let flows = [old.flow, old.flow.opposite()];
    let helds: &[bool] = if zero_g { &[true, false] } else { &[false] };
    let mut best: Option<(usize, f64, Modes)> = None;
    for stuck_wanted in (0..=4usize).rev() {
        for a in c1.iter().take(n1) {
            for b in c2.iter().take(n2) {
                for (v, flow, held) in vv.iter().take(nv).flat_map(|v| {
                    flows
                        .iter()
                        .flat_map(move |f| helds.iter().map(move |h| (v, f, *h)))
                }) {
                    let m = Modes {
                        clutch: [*a, *b],
                        vehicle: *v,
                        flow: *flow,
                        gear_held: held,
                    };
                    // The mesh holds the gear side only with both clutches slipping (a stuck
                    // clutch would stop the motor too; the tie-up already stops it).
                    if held && (a.is_stuck() || b.is_stuck()) {
                        continue;
                    }
                    let n_stuck = a.is_stuck() as usize
                        + b.is_stuck() as usize
                        + matches!(v, VehicleMode::Held) as usize
                        + held as usize;
                    if n_stuck != stuck_wanted {
                        continue;
                    }
                    // A tie-up locks the wheels of the rigid driveline: it is only a mode
                    // together with Held. Behind a compliant shaft the vehicle may still roll.
                    if m.tie_up() && !matches!(v, VehicleMode::Held) && !plant.is_compliant() {
                        continue;
                    }
                    let viol = violation(plant, &m, x, &inp, zero_c, zero_v);
                    if viol == 0.0 {
                        return m;
                    }
                    if best.as_ref().is_none_or(|(_, bv, _)| viol < *bv) {
                        best = Some((n_stuck, viol, m));
                    }
                }
            }
        }
    }
    // No combination is consistent within the tolerances (only on degenerate input): take the
    // least inconsistent one, deterministically.
    best.map(|(_, _, m)| m).unwrap_or(old)
}

/// How far mode `m` is from consistent, in N·m; 0 when consistent.
fn violation(
    plant: &Plant,
    m: &Modes,
    x: &State,
    inp: &Inputs,
    zero_c: [bool; 2],
    zero_v: bool,
) -> f64 {
    let d = plant.driveline();
    let s: Solution = plant.solve_mode(m, x, inp);
    let mut viol = 0.0;
    for k in 0..2 {
        match m.clutch[k] {
            ClutchMode::Stuck => {
                let bound = with_tolerance(d.peak * inp.capacity_nm[k]);
                viol += (libm::fabs(s.clutch_torque_nm[k]) - bound).max(0.0);
            }
            ClutchMode::Slipping(dir) if zero_c[k] => {
                let slip_accel = s.accel_m - d.ratio[k] * s.accel_g;
                viol += (-dir.sign() * slip_accel).max(0.0) * d.j_m;
            }
            ClutchMode::Slipping(_) => {}
        }
    }
    match m.vehicle {
        VehicleMode::Held if m.tie_up() && !plant.is_compliant() => {}
        VehicleMode::Held => {
            viol += (-held_margin(plant, m, x, inp)).max(0.0);
        }
        VehicleMode::Rolling(dir) if zero_v => {
            viol += (-dir.sign() * s.accel_v).max(0.0) * d.j_v;
        }
        VehicleMode::Rolling(_) => {}
    }
    // The final drive's efficiency must match the direction the power really flows: the sign
    // of the gearbox torque times the wheel speed (at standstill, times the direction the
    // machine starts to move).
    if m.gear_held {
        // Held by the mesh: the shaft's torque must fit the band between the efficiencies;
        // the flow direction is not in force.
        return viol + (-crate::compliant::held_gear_margin(d, &s)).max(0.0);
    }
    // Behind a compliant shaft the final drive turns with the gear side.
    let gearbox_nm = d.ratio[0] * s.clutch_torque_nm[0] + d.ratio[1] * s.clutch_torque_nm[1];
    let w = plant.gear_speed(x);
    let along = if w != 0.0 {
        gearbox_nm * w.signum()
    } else if s.accel_g != 0.0 {
        // At standstill the power flows the way the machine is about to move: with the
        // gearbox torque (forward flow, whichever its sign) or against it.
        gearbox_nm * s.accel_g.signum()
    } else {
        // Held: nothing moves, no power flows, and the static torque ratio may be anything
        // between the two efficiencies: either direction is consistent.
        libm::fabs(gearbox_nm)
    };
    // Within `FLOW_TOL_NM` of zero either direction is taken as consistent: near a reversal of
    // the gearbox torque the two flow directions can each imply the other (their gains differ
    // by `1/eta - eta`), and a strict test would switch back and forth at every step.
    viol += (-m.flow.sign() * along - crate::dynamics::FLOW_TOL_NM).max(0.0) * d.eta;
    viol
}

/// How much more the rolling contact could hold in mode `m` (Held) \[N·m\]; negative when it
/// cannot hold.
///
/// At standstill nothing moves and no power flows, so the final drive's torque ratio is not
/// fixed by a direction of flow: like the static friction of its gear mesh, it can take any
/// value between the two efficiencies' (`eta` and `1/eta`). The machine is held if some ratio
/// in that range leaves a reaction within the rolling resistance and the brake: without this a machine held
/// on a downhill by a braking motor torque finds neither flow direction consistent (forward flow
/// lets it roll forward, where the power would flow back; backward flow brakes it backward,
/// where the power would flow forward) and the mode selection switches at every step.
pub(super) fn held_margin(plant: &Plant, m: &Modes, x: &State, inp: &Inputs) -> f64 {
    let bound = with_tolerance(plant.resistance().rolling_nm + inp.brake_nm);
    let hold = |flow| {
        let mm = Modes { flow, ..*m };
        plant.solve_mode(&mm, x, inp).hold_nm
    };
    let (a, b) = (hold(crate::modes::Dir::Pos), hold(crate::modes::Dir::Neg));
    let nearest = if a.min(b) <= 0.0 && a.max(b) >= 0.0 {
        0.0
    } else {
        libm::fabs(a).min(libm::fabs(b))
    };
    bound - nearest
}
