//! The controller a scenario names, built from the scenario's configuration of it and stepped
//! through one type ([`AnyController`]).

use crate::error::SimError;
use crate::scenario::{ControllerKind, Scenario};
use powershift_control::{Command, Controller, Demand, Measurement, Telemetry};

/// Any controller a scenario can name.
// One is built per run and stepped in place: the size difference between variants costs
// nothing, and boxing would put a pointer chase in the sample loop.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum AnyController {
    /// The paper's controller.
    Paper(powershift_control::paper::PaperController),
    /// The open-loop baseline.
    OpenLoop(powershift_control::openloop::OpenLoop),
    /// Hold the engaged gear.
    Hold(powershift_control::hold::HoldGear),
    /// Automatic shifting.
    Auto(powershift_control::auto::AutoShift),
}

impl AnyController {
    /// The adapted friction gains of a controller that adapts them (the paper's, and kind
    /// `auto`'s power shifts).
    pub fn adapted(&self) -> Option<powershift_control::adaptation::Adapted> {
        match self {
            AnyController::Paper(c) => Some(c.adapted()),
            AnyController::Auto(c) => Some(c.adapted()),
            AnyController::OpenLoop(_) | AnyController::Hold(_) => None,
        }
    }
}

impl Controller for AnyController {
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Command, Telemetry) {
        match self {
            AnyController::Paper(c) => c.step(m, d),
            AnyController::OpenLoop(c) => c.step(m, d),
            AnyController::Hold(c) => c.step(m, d),
            AnyController::Auto(c) => c.step(m, d),
        }
    }
}

/// The controller's model of the machine of `sc`
/// ([`crate::scenario::controller_model`]: the clutch friction gains at their nominal 1).
pub fn controller_model(sc: &Scenario) -> powershift_plant::MachineParams {
    crate::scenario::controller_model(&sc.machine)
}

/// Builds the controller a scenario names, with [`controller_model`] as its model.
pub fn build_controller(sc: &Scenario) -> Result<AnyController, SimError> {
    let c = &sc.controller;
    let model = controller_model(sc);
    let gear = sc.start_gear;
    Ok(match c.kind {
        ControllerKind::Paper => AnyController::Paper(c.paper(model, gear, &sc.sensors).build()?),
        ControllerKind::OpenLoop => AnyController::OpenLoop(c.open_loop(model, gear).build()?),
        ControllerKind::Hold => AnyController::Hold(c.hold(model, gear).build()?),
        ControllerKind::Auto => {
            AnyController::Auto(sc.manager.auto(c.paper(model, gear, &sc.sensors)).build()?)
        }
    })
}
