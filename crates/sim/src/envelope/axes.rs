//! The envelope's grid: grade × demand × start speed, each axis `START:STOP:N` from a flag.
//!
//! The demand axis is either **relative** (the default): a fraction `f` of the way from the
//! road's resistance at the point's grade and start speed, `T_v`, to the shift's static limit
//! `T_lim`, `T_d* = T_v + f (T_lim - T_v)`; or **absolute**, in N·m. Relative is the default
//! because the meaningful range moves with the grade: below `T_v` the machine decelerates
//! into the shift (it is no longer a power shift uphill under load), above `T_lim` no gear the
//! shift passes through can carry the demand. On a road whose resistance is at or above the
//! limit, every relative demand is the resistance itself (`f` has no room), which no gear
//! carries. `T_v = r (f_r m g cos a + m g sin a + ½ ρ c_w A v²)` (docs/model.md) at the start
//! speed; `T_lim` is [`feasibility::of`] at standstill for the shift: the motor's torque
//! through each gear the shift passes through, `η R_k T_max`, and the clutches' capacities,
//! the least of them (the motor's power is what the points then test, not what sets the axis).

use super::EnvelopeError;
use powershift_control::feasibility::{self, Manoeuvre};
use powershift_plant::{MachineParams, Range, Resistance, Road};

/// Allowed grades \[%\]: the plant's.
pub const GRADE_RANGE: Range = powershift_plant::road::GRADE_RANGE;
/// Allowed start speeds \[m/s\]: a power shift needs the machine moving forward.
pub const SPEED_RANGE: Range = Range::open_closed(0.0, 60.0);
/// Allowed relative demands \[-\]: up to twice the way to the limit (beyond it the points are
/// infeasible by construction).
pub const FRACTION_RANGE: Range = Range::closed(0.0, 2.0);
/// Allowed absolute demands \[N·m\]: a power shift carries a positive demand.
pub const DEMAND_NM_RANGE: Range = Range::open_closed(0.0, 1e7);
/// Most values on one axis.
pub const MAX_VALUES: usize = 1000;

/// `START:STOP:N` read from `flag`: `N` evenly spaced values, both ends included (`N = 1`
/// gives `START`), each within `allowed`.
pub fn parse_axis(flag: &str, spec: &str, allowed: Range) -> Result<Vec<f64>, EnvelopeError> {
    let bad = |message: String| EnvelopeError::Axis {
        flag: flag.to_string(),
        value: spec.to_string(),
        message,
    };
    let parts: Vec<&str> = spec.split(':').collect();
    let [a, b, n] = parts[..] else {
        return Err(bad("expected START:STOP:N, e.g. 5:30:6".into()));
    };
    let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    let (Some(a), Some(b)) = (num(a), num(b)) else {
        return Err(bad("START and STOP must be finite numbers".into()));
    };
    let n: usize = n
        .trim()
        .parse()
        .ok()
        .filter(|n| (1..=MAX_VALUES).contains(n))
        .ok_or_else(|| bad(format!("N must be a whole number in [1, {MAX_VALUES}]")))?;
    for v in [a, b] {
        if !allowed.contains(v) {
            return Err(bad(format!("{v} is outside {allowed}")));
        }
    }
    if n > 1 && a == b {
        // The same point N times would only repeat one run.
        return Err(bad(format!(
            "START and STOP are both {a}: give N = 1 for one value, or two different ends"
        )));
    }
    Ok((0..n)
        .map(|i| {
            if n == 1 {
                a
            } else {
                a + (b - a) * i as f64 / (n - 1) as f64
            }
        })
        .collect())
}

/// What the demand axis holds.
#[derive(Debug, Clone, PartialEq)]
pub enum DemandAxis {
    /// Fractions of the way from the road's resistance to the shift's limit \[-\].
    Relative(Vec<f64>),
    /// Drive-torque demands \[N·m\].
    Absolute(Vec<f64>),
}

impl DemandAxis {
    /// The axis's values.
    pub fn values(&self) -> &[f64] {
        match self {
            DemandAxis::Relative(v) | DemandAxis::Absolute(v) => v,
        }
    }
}

/// The grid of an envelope study, with what it needs to turn a relative demand into N·m.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvelopeGrid {
    /// Grades \[%\], the slowest axis.
    pub grades: Vec<f64>,
    /// Demands, the middle axis.
    pub demand: DemandAxis,
    /// Start speeds \[m/s\], the fastest axis.
    pub speeds: Vec<f64>,
    /// The scenario's machine (the plant's), for the resistance and the limit.
    pub machine: MachineParams,
    /// The scenario's rolling resistance coefficient \[-\].
    pub rolling_resistance: f64,
    /// The shift the scenario asks for.
    pub manoeuvre: Manoeuvre,
}

/// One point of the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvelopePoint {
    /// Grade \[%\].
    pub grade_percent: f64,
    /// The relative demand, if the axis is relative \[-\].
    pub demand_fraction: Option<f64>,
    /// The drive-torque demand \[N·m\].
    pub demand_nm: f64,
    /// Start speed \[m/s\].
    pub speed_m_s: f64,
    /// The road's resistance at the grade and start speed, `T_v` \[N·m\].
    pub resistance_nm: f64,
    /// The shift's static limit `T_lim` \[N·m\].
    pub limit_nm: f64,
}

impl EnvelopeGrid {
    /// The number of points.
    pub fn len(&self) -> usize {
        self.grades.len() * self.demand.values().len() * self.speeds.len()
    }

    /// Whether the grid has no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The shift's name: `upshift` or `downshift`.
    pub fn shift_name(&self) -> &'static str {
        match self.manoeuvre {
            Manoeuvre::Downshift => "downshift",
            _ => "upshift",
        }
    }

    /// The shift's static limit `T_lim` \[N·m\] (module docs).
    pub fn limit_nm(&self) -> f64 {
        feasibility::of(&self.machine, 0.0, self.manoeuvre, 1.0).max_demand_nm
    }

    /// The road's resistance at `grade_percent` and speed `v` \[N·m\].
    pub fn resistance_nm(&self, grade_percent: f64, v_m_s: f64) -> f64 {
        let road = Road {
            grade_percent,
            rolling_resistance: self.rolling_resistance,
        };
        Resistance::new(&self.machine, &road).steady_nm(v_m_s / self.machine.wheel_radius_m)
    }

    /// Point `index` (below [`EnvelopeGrid::len`]): grade slowest, start speed fastest.
    pub fn point(&self, index: usize) -> EnvelopePoint {
        let (nd, ns) = (self.demand.values().len(), self.speeds.len());
        let grade_percent = self.grades[index / (nd * ns)];
        let d = self.demand.values()[(index / ns) % nd];
        let speed_m_s = self.speeds[index % ns];
        let resistance_nm = self.resistance_nm(grade_percent, speed_m_s);
        let limit_nm = self.limit_nm();
        let (demand_fraction, demand_nm) = match self.demand {
            DemandAxis::Relative(_) => (
                Some(d),
                resistance_nm + d * (limit_nm - resistance_nm).max(0.0),
            ),
            DemandAxis::Absolute(_) => (None, d),
        };
        EnvelopePoint {
            grade_percent,
            demand_fraction,
            demand_nm,
            speed_m_s,
            resistance_nm,
            limit_nm,
        }
    }

    /// The scenario's `--set`s that make point `p`.
    pub fn settings(p: &EnvelopePoint) -> [String; 3] {
        [
            format!("road.grade_percent={:?}", p.grade_percent),
            format!("demand.drive_torque_nm={:?}", p.demand_nm),
            format!("start.speed_m_s={:?}", p.speed_m_s),
        ]
    }
}
