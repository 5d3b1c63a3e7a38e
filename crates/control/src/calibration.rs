//! Calibration maps: a setting given as a table over the drive-torque demand and the vehicle
//! speed, as a TCU's calibrations are ([`CalibrationMap`]).
//!
//! A map holds up to [`MAP_MAX`] breakpoints on each axis and a value at every pair. Between
//! breakpoints it interpolates bilinearly; outside the table it holds the edge's value
//! (clamped, never extrapolated). A one-by-one map is a scalar setting: it returns its value,
//! bit for bit, wherever it is read. The paper controller reads its `Γ2,1` and `Γ2,2` maps
//! once at each shift's request (docs/controller.md, "Calibration maps").

use powershift_plant::Range;

/// The most breakpoints a map has on each axis.
pub const MAP_MAX: usize = 8;

/// A calibration table over demand \[N·m\] (rows) and vehicle speed \[m/s\] (columns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationMap {
    demand_nm: [f64; MAP_MAX],
    n_demand: usize,
    speed_m_s: [f64; MAP_MAX],
    n_speed: usize,
    /// `values[i][j]`: at `demand_nm[i]` and `speed_m_s[j]`.
    values: [[f64; MAP_MAX]; MAP_MAX],
}

/// What is wrong with a map's entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MapProblem {
    /// An axis has no breakpoint, or more than [`MAP_MAX`]; `index` is the count given.
    Count,
    /// The values do not fill the table: `index` is the count given, `value` the count needed.
    Shape,
    /// A breakpoint or a value is not a finite number.
    NotFinite,
    /// A breakpoint is not above the one before it, whose value this is.
    NotIncreasing(f64),
    /// A value is outside the setting's range.
    OutOfRange(Range),
}

/// A map that cannot be used: the field (`gamma_22_map.values`), the entry's index (row-major
/// for values), its value, and what is wrong.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapError {
    /// The map's axis or values, named as the configuration names it.
    pub field: &'static str,
    /// The entry (row-major in the values: `i * n_speed + j`), or a count (see [`MapProblem`]).
    pub index: usize,
    /// The entry's value.
    pub value: f64,
    /// What is wrong with it.
    pub problem: MapProblem,
}

impl core::fmt::Display for MapError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let (field, i, v) = (self.field, self.index, self.value);
        match self.problem {
            MapProblem::Count => write!(
                f,
                "{field} has {i} breakpoints; a map has 1 to {MAP_MAX} on each axis"
            ),
            MapProblem::Shape => write!(
                f,
                "{field} has {i} values; the table needs {v} (one a demand and speed)"
            ),
            MapProblem::NotFinite => write!(f, "{field}[{i}] = {v} is not a finite number"),
            MapProblem::NotIncreasing(prev) => write!(
                f,
                "{field}[{i}] = {v} is not above {field}[{}] = {prev}: breakpoints must be \
                 strictly increasing",
                i.saturating_sub(1)
            ),
            MapProblem::OutOfRange(r) => {
                write!(f, "{field}[{i}] = {v} is outside the allowed range {r}")
            }
        }
    }
}

impl core::error::Error for MapError {}

/// The names a map's fields take in its errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapFields {
    /// The demand axis.
    pub demand_nm: &'static str,
    /// The speed axis.
    pub speed_m_s: &'static str,
    /// The values.
    pub values: &'static str,
}

impl CalibrationMap {
    /// A flat map: `value` everywhere (a scalar setting).
    pub const fn flat(value: f64) -> Self {
        let mut values = [[0.0; MAP_MAX]; MAP_MAX];
        values[0][0] = value;
        Self {
            demand_nm: [0.0; MAP_MAX],
            n_demand: 1,
            speed_m_s: [0.0; MAP_MAX],
            n_speed: 1,
            values,
        }
    }

    /// A map from its breakpoints and its values, row-major (`values[i * speed.len() + j]` at
    /// `demand_nm[i]` and `speed_m_s[j]`), each value checked against `range`; errors name
    /// `fields`.
    pub fn new(
        demand_nm: &[f64],
        speed_m_s: &[f64],
        values: &[f64],
        range: Range,
        fields: MapFields,
    ) -> Result<Self, MapError> {
        let (d, n_demand) = axis(demand_nm, fields.demand_nm)?;
        let (s, n_speed) = axis(speed_m_s, fields.speed_m_s)?;
        let needed = n_demand * n_speed;
        if values.len() != needed {
            return Err(MapError {
                field: fields.values,
                index: values.len(),
                value: needed as f64,
                problem: MapProblem::Shape,
            });
        }
        let mut table = [[0.0; MAP_MAX]; MAP_MAX];
        for (k, &v) in values.iter().enumerate() {
            let problem = if !v.is_finite() {
                Some(MapProblem::NotFinite)
            } else if !range.contains(v) {
                Some(MapProblem::OutOfRange(range))
            } else {
                None
            };
            if let Some(problem) = problem {
                return Err(MapError {
                    field: fields.values,
                    index: k,
                    value: v,
                    problem,
                });
            }
            if let Some(cell) = table
                .get_mut(k / n_speed)
                .and_then(|row| row.get_mut(k % n_speed))
            {
                *cell = v;
            }
        }
        Ok(Self {
            demand_nm: d,
            n_demand,
            speed_m_s: s,
            n_speed,
            values: table,
        })
    }

    /// The demand breakpoints \[N·m\].
    pub fn demand_nm(&self) -> &[f64] {
        self.demand_nm.get(..self.n_demand).unwrap_or(&[])
    }

    /// The speed breakpoints \[m/s\].
    pub fn speed_m_s(&self) -> &[f64] {
        self.speed_m_s.get(..self.n_speed).unwrap_or(&[])
    }

    /// The values at demand breakpoint `i` over the speed breakpoints.
    pub fn row(&self, i: usize) -> &[f64] {
        self.values
            .get(i)
            .and_then(|r| r.get(..self.n_speed))
            .unwrap_or(&[])
    }

    /// Whether the map is one value everywhere.
    pub fn is_flat(&self) -> bool {
        let first = self.values[0][0];
        (0..self.n_demand).all(|i| self.row(i).iter().all(|&v| v == first))
    }

    /// Every value lies in `range` (a map built by [`Self::new`] against a wider range, or a
    /// flat one, is checked again this way).
    pub fn check(&self, range: Range, fields: MapFields) -> Result<(), MapError> {
        for i in 0..self.n_demand {
            for (j, &v) in self.row(i).iter().enumerate() {
                if !range.contains(v) {
                    return Err(MapError {
                        field: fields.values,
                        index: i * self.n_speed + j,
                        value: v,
                        problem: if v.is_finite() {
                            MapProblem::OutOfRange(range)
                        } else {
                            MapProblem::NotFinite
                        },
                    });
                }
            }
        }
        Ok(())
    }

    /// The value at `demand_nm` and `speed_m_s`: bilinear between breakpoints, the edge's
    /// value outside, exact at a breakpoint. A non-finite input reads as the first breakpoint.
    pub fn at(&self, demand_nm: f64, speed_m_s: f64) -> f64 {
        let (i0, i1, t) = locate(self.demand_nm(), demand_nm);
        let (j0, j1, u) = locate(self.speed_m_s(), speed_m_s);
        let v = |i: usize, j: usize| self.values.get(i).and_then(|r| r.get(j)).copied();
        let (Some(v00), Some(v01), Some(v10), Some(v11)) =
            (v(i0, j0), v(i0, j1), v(i1, j0), v(i1, j1))
        else {
            return self.values[0][0];
        };
        lerp(lerp(v00, v01, u), lerp(v10, v11, u), t)
    }
}

/// `a + t (b - a)`: exactly `a` at `t = 0`, and exactly `a` when `b == a` (a flat map).
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    if t == 0.0 { a } else { a + t * (b - a) }
}

/// The interval of `axis` holding `x`, `(lower, upper, fraction)`; clamped to the ends, where
/// both indices are the end's and the fraction 0.
fn locate(axis: &[f64], x: f64) -> (usize, usize, f64) {
    let n = axis.len();
    let first = axis.first().copied().unwrap_or(0.0);
    // NaN and values at or below the first breakpoint read the first (the comparison is false).
    if n < 2 || x.is_nan() || x <= first {
        return (0, 0, 0.0);
    }
    let mut i = 0;
    for (k, &b) in axis.iter().enumerate() {
        if x >= b {
            i = k;
        }
    }
    match (axis.get(i), axis.get(i + 1)) {
        (Some(&lo), Some(&hi)) if x > lo => (i, i + 1, (x - lo) / (hi - lo)),
        _ => (i, i, 0.0),
    }
}

/// Checks one axis: 1 to [`MAP_MAX`] finite breakpoints, strictly increasing.
fn axis(points: &[f64], field: &'static str) -> Result<([f64; MAP_MAX], usize), MapError> {
    let n = points.len();
    if n == 0 || n > MAP_MAX {
        return Err(MapError {
            field,
            index: n,
            value: n as f64,
            problem: MapProblem::Count,
        });
    }
    let mut out = [0.0; MAP_MAX];
    for (k, &p) in points.iter().enumerate() {
        let err = |problem| MapError {
            field,
            index: k,
            value: p,
            problem,
        };
        if !p.is_finite() {
            return Err(err(MapProblem::NotFinite));
        }
        if let Some(&prev) = k.checked_sub(1).and_then(|j| points.get(j))
            && p <= prev
        {
            return Err(err(MapProblem::NotIncreasing(prev)));
        }
        if let Some(o) = out.get_mut(k) {
            *o = p;
        }
    }
    Ok((out, n))
}
