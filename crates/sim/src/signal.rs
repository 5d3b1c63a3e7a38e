//! Time signals of a scenario: a constant, or a table of `[t_s, value]` points.
//!
//! A table is interpolated linearly between its points and held at its first and last values
//! outside them. In a scenario file either form is accepted:
//!
//! ```toml
//! drive_torque_nm = 10000.0
//! drive_torque_nm = [[0.0, 0.0], [0.5, 10000.0], [3.0, 10000.0]]
//! ```

use crate::error::{ScenarioError, check};
use powershift_plant::Range;
use serde::{Deserialize, Deserializer, de::Error as _};

/// A scalar signal of time.
#[derive(Debug, Clone, PartialEq)]
pub enum Signal {
    /// The same value at all times.
    Constant(f64),
    /// Points `(t_s, value)` with strictly increasing times.
    Table(Vec<(f64, f64)>),
}

impl Signal {
    /// Value at time `t_s`.
    pub fn value(&self, t_s: f64) -> f64 {
        match self {
            Signal::Constant(v) => *v,
            Signal::Table(pts) => {
                let (first, last) = (pts[0], pts[pts.len() - 1]);
                if t_s <= first.0 {
                    return first.1;
                }
                if t_s >= last.0 {
                    return last.1;
                }
                // First point strictly after t_s; the table is short, so a binary search is
                // plenty.
                let i = pts.partition_point(|p| p.0 <= t_s);
                let (a, b) = (pts[i - 1], pts[i]);
                a.1 + (b.1 - a.1) * (t_s - a.0) / (b.0 - a.0)
            }
        }
    }

    /// Checks that every value lies in `range` and that the table's times are finite, at least
    /// zero and strictly increasing; the signal is key `field` of the table at `prefix`.
    pub fn validate(
        &self,
        prefix: &str,
        field: &'static str,
        range: Range,
    ) -> Result<(), ScenarioError> {
        self.validate_against(prefix, field, range, "t_s")
    }

    /// [`Signal::validate`] for a table whose first column is `axis` (`t_s`, `x_m`).
    pub fn validate_against(
        &self,
        prefix: &str,
        field: &'static str,
        range: Range,
        axis: &'static str,
    ) -> Result<(), ScenarioError> {
        match self {
            Signal::Constant(v) => check(prefix, field, *v, range),
            Signal::Table(pts) => {
                if pts.is_empty() {
                    return Err(ScenarioError::Form {
                        path: format!("{prefix}{field}"),
                        message: format!("a table needs at least one [{axis}, value] point"),
                    });
                }
                let mut last_t = f64::NEG_INFINITY;
                for (i, (t, v)) in pts.iter().enumerate() {
                    let point = format!("{prefix}{field}[{i}].");
                    check(&point, axis, *t, Range::closed(0.0, 1e9))?;
                    if *t <= last_t {
                        return Err(ScenarioError::Form {
                            path: format!("{point}{axis}"),
                            message: format!(
                                "{} must increase strictly: {t} follows {last_t}",
                                if axis == "t_s" { "times" } else { "distances" }
                            ),
                        });
                    }
                    last_t = *t;
                    check(&point, "value", *v, range)?;
                }
                Ok(())
            }
        }
    }

    /// The signal as JSON: a number or an array of `[t_s, value]` pairs.
    pub fn to_json(&self) -> serde_json::Value {
        match self {
            Signal::Constant(v) => serde_json::json!(v),
            Signal::Table(pts) => {
                serde_json::json!(pts.iter().map(|(t, v)| [*t, *v]).collect::<Vec<_>>())
            }
        }
    }
}

impl<'de> Deserialize<'de> for Signal {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        let num = |v: &toml::Value| match v {
            toml::Value::Float(f) => Some(*f),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        };
        if let Some(x) = num(&v) {
            return Ok(Signal::Constant(x));
        }
        let form = "expected a number or a table of [t_s, value] pairs such as [[0.0, 0.0], [1.0, 5000.0]]";
        let toml::Value::Array(rows) = v else {
            return Err(D::Error::custom(form));
        };
        let mut pts = Vec::with_capacity(rows.len());
        for row in &rows {
            match row {
                toml::Value::Array(pair) if pair.len() == 2 => match (num(&pair[0]), num(&pair[1]))
                {
                    (Some(t), Some(x)) => pts.push((t, x)),
                    _ => return Err(D::Error::custom(form)),
                },
                _ => return Err(D::Error::custom(form)),
            }
        }
        Ok(Signal::Table(pts))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_interpolates_and_holds_its_ends() {
        let s = Signal::Table(vec![(1.0, 0.0), (2.0, 100.0), (4.0, 50.0)]);
        assert_eq!(s.value(0.0), 0.0);
        assert_eq!(s.value(1.5), 50.0);
        assert_eq!(s.value(2.0), 100.0);
        assert_eq!(s.value(3.0), 75.0);
        assert_eq!(s.value(9.0), 50.0);
    }

    #[test]
    fn non_increasing_times_are_rejected_with_their_index() {
        let s = Signal::Table(vec![(0.0, 0.0), (1.0, 1.0), (1.0, 2.0)]);
        let e = s
            .validate("demand.", "drive_torque_nm", Range::closed(-1.0, 10.0))
            .unwrap_err();
        assert!(
            e.to_string().contains("demand.drive_torque_nm[2].t_s"),
            "{e}"
        );
    }
}
