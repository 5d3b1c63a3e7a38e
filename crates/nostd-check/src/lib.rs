//! A `#![no_std]` static library that links the plant, the paper's controller, the automatic
//! controller, the driver model and the feasibility function, and has its
//! own panic handler. It fails to build if any dependency pulls in `std` (E0152, a second
//! `panic_impl`), and fails to link if anything allocates (no global allocator is defined,
//! and `alloc` is not linked). It is a workspace of its own, built with `panic = "abort"` by
//! `.ci/run`:
//!
//! `cargo clippy --manifest-path crates/nostd-check/Cargo.toml --release -- -D warnings`
#![no_std]

use powershift_control::auto::AutoConfig;
use powershift_control::driver::DriverConfig;
use powershift_control::feasibility::{State, feasibility};
use powershift_control::paper::PaperConfig;
use powershift_control::{Controller, Demand, Gear, Measurement};
use powershift_plant::{MachineParams, Plant, Road};

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}

/// Keeps [`powershift_nostd_step`], and so the plant and controller code, in the archive
/// without `no_mangle` (which would need `unsafe`).
#[used]
pub static KEEP: fn(f64, f64, f64) -> f64 = powershift_nostd_step;

/// One controller step on a given input, so that the controller's code is compiled in.
pub fn powershift_nostd_step(omega_m: f64, omega_v: f64, demand: f64) -> f64 {
    let p = MachineParams::wheel_loader_10t();
    let Ok(mut c) = PaperConfig::new(p, Gear::First, 1e-3).build() else {
        return f64::NAN;
    };
    let m = Measurement {
        t_s: 0.0,
        omega_m_rad_s: omega_m,
        omega_v_rad_s: omega_v,
    };
    let d = Demand {
        drive_torque_nm: demand,
        target_gear: Some(Gear::Second),
    };
    let (cmd, _) = c.step(&m, &d);
    // The automatic controller (shift manager, interrupted shift) and the driver model too.
    let Ok(mut a) = AutoConfig::new(PaperConfig::new(p, Gear::First, 1e-3)).build() else {
        return f64::NAN;
    };
    let Ok(mut driver) = DriverConfig::new(p).build() else {
        return f64::NAN;
    };
    let d_auto = Demand {
        drive_torque_nm: driver.step(0.0, 2.0, omega_v * p.wheel_radius_m, None),
        target_gear: None,
    };
    let (cmd_auto, _) = a.step(&m, &d_auto);
    // The feasibility of the demand (a pure function of the model and the state).
    let f = feasibility(
        &p,
        State {
            omega_v_rad_s: omega_v,
            gear: Gear::First,
        },
        demand,
    );
    let plant = Plant::new(p, &Road::default());
    match plant {
        Ok(pl) => {
            cmd.motor_torque_nm
                + cmd_auto.motor_torque_nm
                + pl.params().eta
                + f.shift().max_demand_nm
        }
        Err(_) => f64::NAN,
    }
}
