//! A calibration map across the C ABI ([`PsMap`]): `Γ2,1` and `Γ2,2` as tables over the demand
//! and the vehicle speed at a shift's request ([`powershift_control::calibration`]).

use powershift_control::calibration::{CalibrationMap, MAP_MAX, MapFields};
use powershift_plant::Range;

/// The most breakpoints a [`PsMap`] has on each axis (the control crate's `MAP_MAX`).
pub const PS_MAP_MAX: usize = 8;
const _: () = assert!(PS_MAP_MAX == MAP_MAX);

/// A calibration map: the first `n_demand` × `n_speed` entries are read; `n_demand = 0` means
/// no map (the scalar applies).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PsMap {
    /// Demand breakpoints in use, 0 to 8; 0: no map.
    pub n_demand: u8,
    /// Speed breakpoints in use, 1 to 8.
    pub n_speed: u8,
    /// Demand breakpoints (drive torque at the request) \[N·m\], strictly increasing.
    pub demand_nm: [f64; PS_MAP_MAX],
    /// Speed breakpoints (vehicle speed at the request) \[m/s\], strictly increasing.
    pub speed_m_s: [f64; PS_MAP_MAX],
    /// `values[i][j]` at `demand_nm[i]` and `speed_m_s[j]` \[rad/s²\].
    pub values: [[f64; PS_MAP_MAX]; PS_MAP_MAX],
}

/// Why a map cannot be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum MapRefusal {
    /// An entry in use is NaN or infinite.
    NotFinite,
    /// A count, the breakpoints' order or a value's range.
    OutOfRange,
}

impl PsMap {
    /// No map.
    pub(crate) const NONE: PsMap = PsMap {
        n_demand: 0,
        n_speed: 1,
        demand_nm: [0.0; PS_MAP_MAX],
        speed_m_s: [0.0; PS_MAP_MAX],
        values: [[0.0; PS_MAP_MAX]; PS_MAP_MAX],
    };

    /// The map, `None` for none, checked against `range`.
    pub(crate) fn map(
        &self,
        range: Range,
        fields: MapFields,
    ) -> Result<Option<CalibrationMap>, MapRefusal> {
        let (n_d, n_s) = (usize::from(self.n_demand), usize::from(self.n_speed));
        if n_d == 0 {
            return Ok(None);
        }
        let (Some(d), Some(s)) = (self.demand_nm.get(..n_d), self.speed_m_s.get(..n_s)) else {
            return Err(MapRefusal::OutOfRange);
        };
        let v: Vec<f64> = self.values[..n_d]
            .iter()
            .flat_map(|row| row.iter().take(n_s).copied())
            .collect();
        if !d.iter().chain(s).chain(&v).all(|x| x.is_finite()) {
            return Err(MapRefusal::NotFinite);
        }
        CalibrationMap::new(d, s, &v, range, fields)
            .map(Some)
            .map_err(|_| MapRefusal::OutOfRange)
    }
}
