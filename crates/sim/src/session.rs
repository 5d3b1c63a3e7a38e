//! One run, one controller period at a time: the simulator's loop opened up so that a
//! co-simulation master (the FMU) can drive it with its own inputs.
//!
//! [`Session::start`] does what a run does before and at `t = 0` (the pre-roll of
//! [`crate::preroll::SETTLE_S`], the first command, the actuators at rest); each
//! [`Session::advance`] integrates the plant across one period, steps the controller at the new
//! sample with the demand given and returns that sample's [`TraceRow`]. A whole run (`simulate`)
//! is this loop with the scenario's own demand, so a session fed the same demand gives the same
//! rows, bit for bit.

use crate::error::SimError;
use crate::events::EventLog;
use crate::faults::ActuatorFaults;
use crate::integrator::{self, Stats};
use crate::preroll::settle;
use crate::recorder::TraceRow;
use crate::rng::SplitMix64;
use crate::scenario::Scenario;
use powershift_control::{Command, Controller, Demand, Measurement, Telemetry};
use powershift_plant::model::IDX_OMEGA_V;
use powershift_plant::road::Road;
use powershift_plant::{Plant, State};

/// A run in progress.
#[derive(Debug, Clone)]
pub struct Session<C> {
    plant: Plant,
    x: State,
    ctrl: C,
    cmd: Command,
    tel: Telemetry,
    events: EventLog,
    stats: Stats,
    road: Road,
    period_s: f64,
    max_step_s: f64,
    k: usize,
    demand_nm: f64,
    distance_m: f64,
    faults: Option<ActuatorFaults>,
    /// The task's jitter: the longest delay of a command after its sample \[s\], and the
    /// delays' generator.
    jitter: Option<(f64, SplitMix64)>,
    /// A command not yet acting, and when it will.
    pending: Option<(Command, f64)>,
    /// What the controller read at the present sample.
    measured: Measurement,
}

impl<C: Controller> Session<C> {
    /// Starts `sc` with controller `ctrl` (fresh), which first reads `sense(0, x)` with
    /// demand `d0`; returns the session and the row at `t = 0`.
    pub fn start(
        sc: &Scenario,
        mut ctrl: C,
        d0: &Demand,
        sense: &mut dyn FnMut(f64, &State) -> Measurement,
    ) -> Result<(Session<C>, TraceRow), SimError> {
        let mut plant = Plant::new(sc.machine, &sc.road)?;
        let mut x = plant.initial_state(sc.start_speed_m_s, sc.start_gear);
        // The actuators start at rest at the command held before t = 0 (the last of the
        // pre-roll), and the controller's first command acts from t = 0 on, like every later
        // one.
        let held = settle(sc, &plant, &x, &mut ctrl);
        let measured = sense(0.0, &x);
        let (cmd, tel) = ctrl.step(&measured, d0);
        plant.start(0.0, &mut x, &held.unwrap_or(cmd))?;
        plant.apply_command(0.0, &cmd)?;
        let events = EventLog::new(&plant);
        let s = Session {
            plant,
            x,
            ctrl,
            cmd,
            tel,
            events,
            stats: Stats::default(),
            road: sc.road,
            period_s: sc.controller.period_s,
            max_step_s: sc.max_step_s,
            k: 0,
            demand_nm: d0.drive_torque_nm,
            distance_m: 0.0,
            faults: None,
            jitter: (sc.controller.jitter_s > 0.0).then(|| {
                // Its own stream, apart from the sensors' noise.
                let seed = sc.sensors.seed ^ 0x6a09_e667_f3bc_c908;
                (sc.controller.jitter_s, SplitMix64::new(seed))
            }),
            pending: None,
            measured,
        };
        let row = s.row();
        Ok((s, row))
    }

    /// Integrates across one period to `t_{k+1} = (k+1) · period`, then steps the controller
    /// there on `sense` with demand `d` and applies its command; returns the row at `t_{k+1}`.
    pub fn advance(
        &mut self,
        d: &Demand,
        sense: &mut dyn FnMut(f64, &State) -> Measurement,
    ) -> Result<TraceRow, SimError> {
        self.integrate()?;
        self.control(d, sense)
    }

    /// The first half of [`Session::advance`]: the plant across one period, under the held
    /// command, to the next sample. The session then waits for [`Session::control`].
    pub fn integrate(&mut self) -> Result<(), SimError> {
        let t = self.t_s();
        let t_next = (self.k + 1) as f64 * self.period_s;
        let v0 = self.x[IDX_OMEGA_V];
        let mut from = t;
        if let Some((cmd, at)) = self.pending.take() {
            // The task's jitter: the last command acts only from `at` on.
            self.span(from, at)?;
            self.plant.apply_command(at, &cmd)?;
            from = at;
        }
        self.span(from, t_next)?;
        // The distance by the trapezoidal rule on the sampled wheel speed: what a road table
        // against distance needs, at the controller's rate.
        self.distance_m +=
            0.5 * (v0 + self.x[IDX_OMEGA_V]) * self.plant.params().wheel_radius_m * (t_next - t);
        self.k += 1;
        Ok(())
    }

    /// The plant from `t0` to `t1` under the commands applied.
    fn span(&mut self, t0: f64, t1: f64) -> Result<(), SimError> {
        if t1 <= t0 {
            return Ok(());
        }
        let events = &mut self.events;
        integrator::advance(
            &mut self.plant,
            &mut self.x,
            t0,
            t1,
            self.max_step_s,
            &mut self.stats,
            &mut |t_ev, p: &Plant, xe| events.observe(t_ev, p, xe),
        )?;
        Ok(())
    }

    /// The second half of [`Session::advance`]: the controller at the present sample on
    /// `sense` with demand `d`, its command applied; returns the sample's row.
    pub fn control(
        &mut self,
        d: &Demand,
        sense: &mut dyn FnMut(f64, &State) -> Measurement,
    ) -> Result<TraceRow, SimError> {
        let t = self.t_s();
        self.measured = sense(t, &self.x);
        (self.cmd, self.tel) = self.ctrl.step(&self.measured, d);
        let applied = match self.faults.as_mut() {
            None => self.cmd,
            Some(f) => {
                let (cmd, lags) = f.apply(t, &self.cmd, &self.plant, &self.x);
                if f.lags_changed(lags) {
                    self.plant.set_actuator_lags(t, lags);
                }
                cmd
            }
        };
        match self.jitter.as_mut() {
            Some((max_s, rng)) => {
                // Checked before it waits, so that a bad command fails at its sample.
                self.plant.check_command(&applied)?;
                self.pending = Some((applied, t + *max_s * rng.unit()));
            }
            None => self.plant.apply_command(t, &applied)?,
        }
        self.demand_nm = d.drive_torque_nm;
        Ok(self.row())
    }

    /// Injects `faults` between the controller and the plant from the next command on
    /// ([`crate::faults`]); the trace keeps the controller's commands in its `*_cmd_*` columns.
    pub fn set_actuator_faults(&mut self, faults: ActuatorFaults) {
        self.faults = (!faults.is_empty()).then_some(faults);
    }

    /// Changes the road from now on (grade and rolling resistance), if it differs: the caller
    /// checks the ranges ([`powershift_plant::road::GRADE_RANGE`]).
    pub fn set_road(&mut self, road: Road) {
        if road != self.road {
            let t = self.t_s();
            self.plant.set_road(t, &mut self.x, &road);
            self.road = road;
        }
    }

    /// The row of the present sample.
    pub fn row(&self) -> TraceRow {
        TraceRow {
            grade_percent: self.road.grade_percent,
            distance_m: self.distance_m,
            measured_rad_s: [self.measured.omega_m_rad_s, self.measured.omega_v_rad_s],
            measured_slip_rad_s: {
                let ratio = self.plant.driveline().ratio;
                let m = &self.measured;
                [0, 1].map(|k| m.omega_m_rad_s - ratio[k] * m.omega_v_rad_s)
            },
            ..TraceRow::new(
                &self.plant,
                self.t_s(),
                &self.x,
                &self.cmd,
                &self.tel,
                self.demand_nm,
            )
        }
    }

    /// Distance driven since the start, trapezoidal on the sampled speed \[m\].
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    /// The telemetry of the present sample.
    pub fn telemetry(&self) -> &Telemetry {
        &self.tel
    }

    /// Time of the present sample, `k · period` \[s\].
    pub fn t_s(&self) -> f64 {
        self.k as f64 * self.period_s
    }
    /// Index `k` of the present sample.
    pub fn sample(&self) -> usize {
        self.k
    }
    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }
    /// The plant's state.
    pub fn state(&self) -> &State {
        &self.x
    }
    /// The controller.
    pub fn controller(&self) -> &C {
        &self.ctrl
    }
    /// The mode events so far.
    pub fn events(&self) -> &EventLog {
        &self.events
    }
    /// The integrator's counters.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }
}
