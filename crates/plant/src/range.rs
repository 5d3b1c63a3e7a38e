//! Allowed ranges of values, and the one error that names a value outside its range.
//!
//! Every layer reuses [`RangeError`]: the machine parameters, the controllers' settings and,
//! with the scenario key's path in front, the scenario loader.

use core::fmt;

/// An allowed interval of a parameter, with open or closed ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Whether `lo` itself is allowed.
    pub lo_closed: bool,
    /// Whether `hi` itself is allowed.
    pub hi_closed: bool,
}

impl Range {
    /// `(lo, hi]`.
    pub const fn open_closed(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_closed: false,
            hi_closed: true,
        }
    }
    /// `[lo, hi]`.
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_closed: true,
            hi_closed: true,
        }
    }
    /// `(lo, hi)`.
    pub const fn open(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_closed: false,
            hi_closed: false,
        }
    }
    /// Whether `v` is finite and inside the range.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && (if self.lo_closed {
                v >= self.lo
            } else {
                v > self.lo
            })
            && (if self.hi_closed {
                v <= self.hi
            } else {
                v < self.hi
            })
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let l = if self.lo_closed { '[' } else { '(' };
        let r = if self.hi_closed { ']' } else { ')' };
        write!(f, "{l}{}, {}{r}", self.lo, self.hi)
    }
}

/// A number as an error message shows it: plainly in the usual range, in scientific notation
/// beyond it (`1e300`, not its 301 digits; `1e-9`, not `0.000000001`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShownValue(pub f64);

impl fmt::Display for ShownValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = libm::fabs(self.0);
        if self.0 == 0.0 || !self.0.is_finite() || (1e-4..1e15).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// A value outside its allowed range, or not finite: the field, the value and the range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeError {
    /// The field's name (a machine parameter, a controller setting).
    pub field: &'static str,
    /// The rejected value.
    pub value: f64,
    /// The allowed range.
    pub range: Range,
}

impl RangeError {
    /// `Ok` if `range` contains `value`, else the error naming `field`.
    pub fn check(field: &'static str, value: f64, range: Range) -> Result<(), RangeError> {
        if range.contains(value) {
            Ok(())
        } else {
            Err(RangeError {
                field,
                value,
                range,
            })
        }
    }
}

impl fmt::Display for RangeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let value = ShownValue(self.value);
        write!(
            f,
            "{} = {value} is outside the allowed range {}",
            self.field, self.range
        )
    }
}

impl core::error::Error for RangeError {}
