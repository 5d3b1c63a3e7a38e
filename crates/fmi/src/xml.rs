//! `modelDescription.xml` of an FMU, made from its variable table and start values.

use crate::instance::Instance;
use crate::vars::{Causality, Type, Variant};
use powershift_sim::recorder::fmt_f64;

/// An FMI unit name for one of the project's unit strings (`"kg m^2"` → `"kg.m2"`), or `None`
/// for a dimensionless `-`.
pub fn unit_name(unit: &str) -> Option<String> {
    match unit {
        "" | "-" | "1" => None,
        u => Some(u.replace(' ', ".").replace('^', "")),
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The model description of `inst` (its variant and the start values of its scenario), with
/// `stop_time_s` as the default experiment's stop time.
pub fn model_description(inst: &Instance, stop_time_s: f64) -> Result<String, String> {
    let variant = inst.variant();
    let sc = inst.scenario().map_err(|e| e.0)?;
    let title = match variant {
        Variant::ClosedLoop => "HST + DCT drivetrain with the paper's power-shift controller",
        Variant::ControllerOnly => "the paper's power-shift controller for an HST + DCT drivetrain",
    };
    let mut units: Vec<String> = inst
        .vars()
        .iter()
        .filter_map(|v| unit_name(v.unit))
        .collect();
    units.sort();
    units.dedup();
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{id}\" guid=\"{guid}\" \
         description=\"{desc}\" generationTool=\"powershift {ver}\" \
         variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">\n",
        id = variant.model_identifier(),
        guid = variant.guid(),
        desc = esc(&format!("powershift: {title}; scenario {}", sc.name)),
        ver = env!("CARGO_PKG_VERSION"),
    ));
    x.push_str(&format!(
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" \
         canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"false\" \
         canNotUseMemoryManagementFunctions=\"true\" canInterpolateInputs=\"false\"/>\n",
        variant.model_identifier()
    ));
    x.push_str("  <UnitDefinitions>\n");
    for u in &units {
        x.push_str(&format!("    <Unit name=\"{}\"/>\n", esc(u)));
    }
    x.push_str("  </UnitDefinitions>\n");
    x.push_str(&format!(
        "  <DefaultExperiment startTime=\"0\" stopTime=\"{}\" stepSize=\"{}\"/>\n",
        fmt_f64(stop_time_s),
        fmt_f64(sc.controller.period_s)
    ));
    x.push_str("  <ModelVariables>\n");
    let mut outputs = Vec::new();
    for (i, (v, start)) in inst.vars().iter().zip(inst.start_values()).enumerate() {
        let (causality, variability, initial) = match (v.causality, v.ty) {
            (Causality::Parameter, _) => ("parameter", "fixed", Some("exact")),
            (Causality::Input, Type::Real) => ("input", "continuous", None),
            (Causality::Input, Type::Integer) => ("input", "discrete", None),
            (Causality::Output, Type::Real) => ("output", "continuous", Some("calculated")),
            (Causality::Output, Type::Integer) => ("output", "discrete", Some("calculated")),
        };
        if v.causality == Causality::Output {
            outputs.push(i + 1);
        }
        x.push_str(&format!(
            "    <!-- index {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{i}\" \
             description=\"{}\" causality=\"{causality}\" variability=\"{variability}\"{}>\n",
            i + 1,
            esc(&v.name),
            esc(&v.description),
            initial.map_or(String::new(), |s| format!(" initial=\"{s}\"")),
        ));
        let mut attrs = String::new();
        if v.causality != Causality::Output {
            match v.ty {
                Type::Real => attrs.push_str(&format!(" start=\"{}\"", fmt_f64(*start))),
                Type::Integer => attrs.push_str(&format!(" start=\"{}\"", *start as i64)),
            }
        }
        if let Some(r) = v.range {
            match v.ty {
                Type::Real => attrs.push_str(&format!(
                    " min=\"{}\" max=\"{}\"",
                    fmt_f64(r.lo),
                    fmt_f64(r.hi)
                )),
                Type::Integer => {
                    attrs.push_str(&format!(" min=\"{}\" max=\"{}\"", r.lo as i64, r.hi as i64))
                }
            }
        }
        if v.ty == Type::Real
            && let Some(u) = unit_name(v.unit)
        {
            attrs.push_str(&format!(" unit=\"{}\"", esc(&u)));
        }
        let tag = match v.ty {
            Type::Real => "Real",
            Type::Integer => "Integer",
        };
        x.push_str(&format!("      <{tag}{attrs}/>\n    </ScalarVariable>\n"));
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    for i in &outputs {
        x.push_str(&format!("      <Unknown index=\"{i}\"/>\n"));
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for i in &outputs {
        x.push_str(&format!("      <Unknown index=\"{i}\"/>\n"));
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(x)
}
