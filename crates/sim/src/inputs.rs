//! The inputs of a run that vary along it: the demand, or the driver model that makes it, and
//! the road's grade.
//!
//! Without a driver the demand is the scenario's table against time. With `[driver]` the PI
//! driver model ([`powershift_control::driver`]) reads the measured output speed (the same
//! reading the transmission controller gets at that sample; at `t = 0` the start speed) and the
//! target speed at that time or distance, and its anti-windup sees the drive torque the
//! controller tracked at the sample before. A grade table sets the road for the period after
//! each sample, at the distance driven so far.

use crate::error::SimError;
use crate::scenario::{Profile, Scenario};
use powershift_control::driver::SpeedDriver;
use powershift_control::{Demand, Measurement};
use powershift_plant::Road;

/// The inputs of a run that vary along it.
#[derive(Debug, Clone)]
pub struct Inputs {
    driver: Option<(SpeedDriver, Profile)>,
    grade: Option<Profile>,
    rolling: f64,
    radius_m: f64,
    /// The driver's present target speed \[m/s\].
    pub target_m_s: Option<f64>,
    started: bool,
}

impl Inputs {
    /// The inputs of `sc`.
    pub fn new(sc: &Scenario) -> Result<Self, SimError> {
        let driver = match &sc.driver {
            None => None,
            Some(d) => {
                let mut dr = d.config.build().map_err(SimError::Driver)?;
                let target = d.target_speed.value(0.0, 0.0);
                dr.preset(sc.demand.value(0.0), target, sc.start_speed_m_s);
                Some((dr, d.target_speed.clone()))
            }
        };
        Ok(Self {
            driver,
            grade: sc.grade_profile.clone(),
            rolling: sc.road.rolling_resistance,
            radius_m: sc.machine.wheel_radius_m,
            target_m_s: None,
            started: false,
        })
    }

    /// The demand at `t = 0`, from the start speed.
    pub fn first(&mut self, sc: &Scenario) -> Demand {
        let m = Measurement {
            t_s: 0.0,
            omega_m_rad_s: 0.0,
            omega_v_rad_s: sc.start_speed_m_s / self.radius_m,
        };
        self.demand(sc, &m, sc.demand.value(0.0), 0.0)
    }

    /// The demand at the sample of `m`, with `tracked_nm` the torque the controller tracked
    /// at the sample before and `x_m` the distance so far.
    pub fn demand(&mut self, sc: &Scenario, m: &Measurement, tracked_nm: f64, x_m: f64) -> Demand {
        let t = m.t_s;
        let target_gear = sc.shift.filter(|s| t >= s.at_s).map(|s| s.to_gear);
        let drive_torque_nm = match self.driver.as_mut() {
            None => sc.demand.value(t),
            Some((dr, target)) => {
                let v_star = target.value(t, x_m);
                self.target_m_s = Some(v_star);
                let tracked = self.started.then_some(tracked_nm);
                self.started = true;
                dr.step(t, v_star, m.omega_v_rad_s * self.radius_m, tracked)
            }
        };
        Demand {
            drive_torque_nm,
            target_gear,
        }
    }

    /// The road for the period after time `t_s` at distance `x_m`, if the grade varies.
    pub fn road(&self, t_s: f64, x_m: f64) -> Option<Road> {
        self.grade.as_ref().map(|g| Road {
            grade_percent: g.value(t_s, x_m),
            rolling_resistance: self.rolling,
        })
    }
}
