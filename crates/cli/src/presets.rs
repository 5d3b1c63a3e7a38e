//! `powershift presets`: the machine presets with their key figures.

use anyhow::Result;
use powershift_plant::PRESETS;

/// Prints every preset.
pub fn run() -> Result<()> {
    for p in PRESETS {
        let m = &p.params();
        say!("{}", p.name);
        say!("  {}", p.description);
        say!(
            "  mass {:.0} kg, wheel radius {:.3} m, ratios i1 {} i2 {} final {:.3}, eta {}; J_m {:.2} kg m2",
            m.mass_kg,
            m.wheel_radius_m,
            m.i_1,
            m.i_2,
            m.i_final,
            m.eta,
            m.j_m_kg_m2
        );
        say!(
            "  motor {:.0} N m, {:.0} kW, {:.0} rpm; clutch clamp {:.0} N m; theta_m {} s, theta_c {} s",
            m.motor_torque_max_nm,
            m.motor_power_max_w / 1e3,
            m.motor_speed_max_rad_s * 60.0 / std::f64::consts::TAU,
            m.clutch_capacity_max_nm,
            m.theta_m_s,
            m.theta_c1_s
        );
    }
    Ok(())
}
