//! The FMU parameters of the `Γ2,1` and `Γ2,2` calibration maps
//! ([`powershift_control::calibration`]): for each, its breakpoint counts (`n_demand` 0 means no
//! map: the scalar parameter applies), [`MAP_MAX`] demand and speed breakpoints and
//! `MAP_MAX × MAP_MAX` values, counted from 0 as in a scenario's arrays (docs/fmu.md).

use powershift_control::calibration::{CalibrationMap, MAP_MAX};
use powershift_plant::Range;
use powershift_sim::Scenario;

/// Which entry of which map a parameter is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapVar {
    /// 0: `Γ2,1`, 1: `Γ2,2`.
    pub map: usize,
    /// The entry.
    pub entry: MapEntry,
}

/// An entry of a map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapEntry {
    /// The number of demand breakpoints in use; 0: no map.
    NDemand,
    /// The number of speed breakpoints in use.
    NSpeed,
    /// Demand breakpoint `i` \[N·m\].
    Demand(usize),
    /// Speed breakpoint `j` \[m/s\].
    Speed(usize),
    /// The value at demand `i` and speed `j` \[rad/s²\].
    Value(usize, usize),
}

/// The scalar key and the map key of each map.
const KEYS: [(&str, &str); 2] = [
    ("controller.gamma_21", "controller.gamma_21_map"),
    ("controller.gamma_22", "controller.gamma_22_map"),
];

/// One map parameter: its name, whether it is an integer, its unit, range and description.
pub struct MapParam {
    /// Name in `modelDescription.xml`.
    pub name: String,
    /// An `fmi2Integer` (the counts), else `fmi2Real`.
    pub integer: bool,
    /// SI unit, or `""`.
    pub unit: &'static str,
    /// Allowed values, if bounded.
    pub range: Option<Range>,
    /// What it is.
    pub description: String,
    /// Its entry.
    pub entry: MapVar,
}

fn var(
    name: String,
    integer: bool,
    unit: &'static str,
    range: Option<Range>,
    description: String,
    entry: MapVar,
) -> MapParam {
    MapParam {
        name,
        integer,
        unit,
        range,
        description,
        entry,
    }
}

/// The maps' parameters, `Γ2,1`'s then `Γ2,2`'s.
pub fn map_parameters() -> Vec<MapParam> {
    let mut v = Vec::new();
    for (map, (_, key)) in KEYS.iter().enumerate() {
        let range = [
            powershift_control::paper::GAMMA_21_RANGE,
            powershift_control::paper::GAMMA_22_RANGE,
        ][map];
        let mv = |entry| MapVar { map, entry };
        let max = MAP_MAX as f64;
        v.push(var(
            format!("{key}.n_demand"),
            true,
            "",
            Some(Range::closed(0.0, max)),
            format!(
                "demand breakpoints of the map in use [0, {MAP_MAX}]; 0: no map, the scalar applies"
            ),
            mv(MapEntry::NDemand),
        ));
        v.push(var(
            format!("{key}.n_speed"),
            true,
            "",
            Some(Range::closed(1.0, max)),
            format!("speed breakpoints of the map in use [1, {MAP_MAX}]"),
            mv(MapEntry::NSpeed),
        ));
        for i in 0..MAP_MAX {
            v.push(var(
                format!("{key}.demand_nm_{i}"),
                false,
                "N.m",
                None,
                format!("demand breakpoint {i} (drive torque at the request), strictly increasing"),
                mv(MapEntry::Demand(i)),
            ));
        }
        for j in 0..MAP_MAX {
            v.push(var(
                format!("{key}.speed_m_s_{j}"),
                false,
                "m/s",
                None,
                format!("speed breakpoint {j} (vehicle speed at the request), strictly increasing"),
                mv(MapEntry::Speed(j)),
            ));
        }
        for i in 0..MAP_MAX {
            for j in 0..MAP_MAX {
                v.push(var(
                    format!("{key}.value_{i}_{j}"),
                    false,
                    "rad/s2",
                    Some(range),
                    format!("value at demand breakpoint {i} and speed breakpoint {j} {range}"),
                    mv(MapEntry::Value(i, j)),
                ));
            }
        }
    }
    v
}

/// A map parameter's start value from the scenario: its map, or none (the scalar's value in
/// every value, so that a map switched on by its counts alone is flat).
pub fn start_value(mv: MapVar, sc: &Scenario) -> f64 {
    let c = &sc.controller;
    let (scalar, map) = [(c.gamma_21, c.gamma_21_map), (c.gamma_22, c.gamma_22_map)][mv.map];
    let m = map.unwrap_or(CalibrationMap::flat(scalar));
    let given = map.is_some();
    match mv.entry {
        MapEntry::NDemand => {
            if given {
                m.demand_nm().len() as f64
            } else {
                0.0
            }
        }
        MapEntry::NSpeed => m.speed_m_s().len() as f64,
        MapEntry::Demand(i) => m.demand_nm().get(i).copied().unwrap_or(0.0),
        MapEntry::Speed(j) => m.speed_m_s().get(j).copied().unwrap_or(0.0),
        MapEntry::Value(i, j) => m.row(i).get(j).copied().unwrap_or(scalar),
    }
}

/// The `--set`s of the maps and their scalars: each key of the file removed (set, then unset,
/// which works whether the file gives it or not), then the scalar, or the map of the first
/// `n_demand × n_speed` entries.
pub fn sets(param: impl Fn(MapVar) -> f64, scalar: impl Fn(&str) -> f64) -> Vec<String> {
    let mut out = Vec::new();
    for (map, (s_key, m_key)) in KEYS.iter().enumerate() {
        let get = |entry| param(MapVar { map, entry });
        out.push(format!("{s_key}=1.0"));
        out.push(format!("{s_key}="));
        out.push(format!("{m_key}={{}}"));
        out.push(format!("{m_key}="));
        let n_d = get(MapEntry::NDemand) as usize;
        if n_d == 0 {
            out.push(format!("{s_key}={:?}", scalar(s_key)));
            continue;
        }
        let n_s = get(MapEntry::NSpeed) as usize;
        let list = |xs: Vec<f64>| {
            xs.iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let demand = list((0..n_d).map(|i| get(MapEntry::Demand(i))).collect());
        let speed = list((0..n_s).map(|j| get(MapEntry::Speed(j))).collect());
        let rows: Vec<String> = (0..n_d)
            .map(|i| {
                format!(
                    "[{}]",
                    list((0..n_s).map(|j| get(MapEntry::Value(i, j))).collect())
                )
            })
            .collect();
        out.push(format!(
            "{m_key}={{demand_nm = [{demand}], speed_m_s = [{speed}], values = [{}]}}",
            rows.join(", ")
        ));
    }
    out
}
