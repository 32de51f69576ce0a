//! `modelDescription.xml` and the documentation's variables table, both
//! generated from [`VARIABLES`] (the same table the FMU's value references
//! come from), and the GUID: a hash of the XML, so any change of the
//! interface changes it and `fmi2Instantiate` rejects a stale description.

use super::variables::{Causality, VarType, UNITS, VARIABLES};
use super::{default_scene, default_scene_name, MODEL_IDENTIFIER};
use crate::error::Result;

/// Default experiment of the FMU: start (s), stop (s), step (s).
pub const DEFAULT_EXPERIMENT: (f64, f64, f64) = (0.0, 1.0, 0.01);

/// Log categories: (name, description). Errors are always logged.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logStatusError",
        "Errors: rejected calls, invalid values, solver failures",
    ),
    (
        "logStatusWarning",
        "Warnings, e.g. inputs ignored by a scene without inflow",
    ),
    ("logInfo", "Progress: initialization, state save/restore"),
];

/// Stands for the GUID (instantiation token) while it is computed.
pub(crate) const GUID_PLACEHOLDER: &str = "@GUID@";

/// The rows of [`VARIABLES`] FMI 2.0 has: all but the structural
/// parameters (FMI 3.0 only; they are the last rows, so the FMI 2.0
/// indices are the table's).
pub fn fmi2_variables() -> impl Iterator<Item = &'static super::variables::Var> {
    VARIABLES.iter().filter(|v| !v.is_structural())
}

/// Escapes text for an XML attribute or element.
pub fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            '\n' => o.push_str("&#10;"),
            c => o.push(c),
        }
    }
    o
}

fn fnv1a(seed: u64, data: &[u8]) -> u64 {
    let mut h = seed;
    for &b in data {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// `<UnitDefinitions>` of `units`, `<LogCategories>` and
/// `<DefaultExperiment>`: the same in the FMI 2.0 and 3.0 descriptions.
pub(crate) fn units_categories_experiment(units: &[(&str, [i32; 3])]) -> String {
    let mut x = String::new();
    let (t0, t1, dt) = DEFAULT_EXPERIMENT;
    x.push_str("  <UnitDefinitions>\n");
    for (n, [kg, m, s]) in units {
        let mut b = String::new();
        for (k, e) in [("kg", kg), ("m", m), ("s", s)] {
            if *e != 0 {
                b.push_str(&format!(" {k}=\"{e}\""));
            }
        }
        x.push_str(&format!(
            "    <Unit name=\"{}\">\n      <BaseUnit{b}/>\n    </Unit>\n",
            xml_escape(n)
        ));
    }
    x.push_str("  </UnitDefinitions>\n  <LogCategories>\n");
    for (n, d) in LOG_CATEGORIES {
        x.push_str(&format!(
            "    <Category name=\"{n}\" description=\"{}\"/>\n",
            xml_escape(d)
        ));
    }
    x.push_str("  </LogCategories>\n");
    x.push_str(&format!(
        "  <DefaultExperiment startTime=\"{t0:?}\" stopTime=\"{t1:?}\" stepSize=\"{dt:?}\"/>\n"
    ));
    x
}

fn description_with(guid: &str) -> Result<String> {
    let scene = default_scene()?;
    let name = default_scene_name();
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{MODEL_IDENTIFIER}\" guid=\"{guid}\"\n  \
         description=\"{}\"\n  version=\"{}\" generationTool=\"weirsph {}\"\n  \
         variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n",
        xml_escape(&format!(
            "2-D SPH flow over a sharp-crested weir (default scene: {name})"
        )),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
    ));
    x.push_str(&format!(
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\"\n    \
         canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\"\n    \
         maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\"\n    \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\"\n    \
         canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\"\n    \
         providesDirectionalDerivative=\"false\"/>\n"
    ));
    x.push_str(&units_categories_experiment(UNITS));
    x.push_str("  <ModelVariables>\n");
    for (i, v) in fmi2_variables().enumerate() {
        x.push_str(&format!(
            "    <!-- index {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\" causality=\"{}\" variability=\"{}\"\n      description=\"{}\">\n",
            i + 1,
            v.name,
            v.vr,
            v.causality.as_str(),
            v.variability.as_str(),
            xml_escape(v.description)
        ));
        let mut attrs = String::new();
        if let Some(u) = v.unit {
            attrs.push_str(&format!(" unit=\"{}\"", xml_escape(u)));
        }
        let num = |f: f64| {
            if v.ty == VarType::Integer {
                format!("{}", f as i64)
            } else {
                format!("{f:?}")
            }
        };
        let (min, max) = v.range(&scene);
        if let Some(m) = min {
            attrs.push_str(&format!(" min=\"{}\"", num(m)));
        }
        if let Some(m) = max {
            attrs.push_str(&format!(" max=\"{}\"", num(m)));
        }
        if let Some(s) = v.start(&scene, name) {
            attrs.push_str(&format!(" start=\"{}\"", xml_escape(&s.to_xml())));
        }
        x.push_str(&format!(
            "      <{}{attrs}/>\n    </ScalarVariable>\n",
            v.ty.as_str()
        ));
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    let index = |pred: &dyn Fn(Causality) -> bool| -> Vec<usize> {
        fmi2_variables()
            .enumerate()
            .filter(|(_, v)| pred(v.causality))
            .map(|(i, _)| i + 1)
            .collect()
    };
    for i in index(&|c| c == Causality::Output) {
        x.push_str(&format!("      <Unknown index=\"{i}\"/>\n"));
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for i in index(&|c| matches!(c, Causality::Output | Causality::CalculatedParameter)) {
        x.push_str(&format!("      <Unknown index=\"{i}\"/>\n"));
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(x)
}

/// The GUID: a 128-bit hash of the model description (without the GUID).
pub fn guid() -> Result<String> {
    Ok(token_of(&description_with(GUID_PLACEHOLDER)?))
}

/// A 128-bit hash of `x`, formatted as a GUID `{8-4-4-4-12}`.
pub(crate) fn token_of(x: &str) -> String {
    let a = fnv1a(0xcbf2_9ce4_8422_2325, x.as_bytes());
    let b = fnv1a(0x6c62_272e_07bb_0142, x.as_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// The complete `modelDescription.xml`.
pub fn model_description_xml() -> Result<String> {
    Ok(description_with(GUID_PLACEHOLDER)?.replacen(GUID_PLACEHOLDER, &guid()?, 1))
}

/// HTML `<table>` of the variables (name, value reference, causality,
/// variability, type, unit, start, min, max, description), for the
/// documentation.
pub fn variables_html_table() -> Result<String> {
    let scene = default_scene()?;
    let name = default_scene_name();
    let mut h = String::from(
        "<table>\n<tr><th>Name</th><th>VR</th><th>Causality</th><th>Variability</th>\
         <th>Type</th><th>Unit</th><th>Start</th><th>Min</th><th>Max</th><th>Description</th></tr>\n",
    );
    for v in VARIABLES {
        let start = v
            .start(&scene, name)
            .map_or("(calculated)".to_string(), |s| s.to_xml());
        let (min, max) = v.range(&scene);
        let num = |b: Option<f64>| b.map_or(String::new(), |x| x.to_string());
        h.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            v.name,
            v.vr,
            v.causality.as_str(),
            v.variability.as_str(),
            v.ty.as_str(),
            v.unit.unwrap_or(""),
            xml_escape(&start),
            num(min),
            num(max),
            xml_escape(v.description)
        ));
    }
    for a in super::arrays::ARRAYS {
        let size = VARIABLES
            .iter()
            .find(|v| v.role == a.size)
            .map_or("", |v| v.name);
        h.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>Float64[{size}] \
             (FMI 3.0 only)</td><td>{}</td><td>(calculated)</td><td></td><td></td><td>{}</td></tr>\n",
            a.name,
            a.vr,
            a.causality.as_str(),
            a.variability.as_str(),
            a.unit,
            xml_escape(a.description)
        ));
    }
    h.push_str("</table>\n");
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn description_is_well_formed_and_stable() {
        let x = model_description_xml().unwrap();
        let g = guid().unwrap();
        assert!(x.contains(&format!("guid=\"{g}\"")));
        assert_eq!(x, model_description_xml().unwrap());
        assert_eq!(g.len(), 38);
        for v in fmi2_variables() {
            assert!(x.contains(&format!("name=\"{}\"", v.name)));
        }
        let n = fmi2_variables().count();
        assert_eq!(n, VARIABLES.len() - 2);
        assert!(!x.contains("n_face"));
        assert_eq!(x.matches("<ScalarVariable").count(), n);
        assert_eq!(x.matches("</ScalarVariable>").count(), n);
    }
}
