//! The FMI 3.0 `modelDescription.xml`, generated from the same tables as
//! the FMI 2.0 one ([`VARIABLES`], [`ARRAYS`]), and its instantiation
//! token (a hash of the XML, so any change of the interface changes it).
//!
//! FMI 3.0 differences: typed elements (`Float64`, `Int32`, `UInt64`,
//! `Boolean`, `String` with a `<Start>` child), one `independent` variable
//! (`time`), the structural parameters `n_face` and `n_surface` (UInt64, as
//! array sizes are), the arrays with `<Dimension valueReference=…/>`, and
//! value references instead of indices in `<ModelStructure>`.

use crate::error::Result;
use crate::ffi::arrays::ARRAYS;
use crate::ffi::model_description::{
    token_of, units_categories_experiment, xml_escape, GUID_PLACEHOLDER,
};
use crate::ffi::variables::{Causality, Var, VarType, UNITS, VARIABLES};
use crate::ffi::{default_scene, default_scene_name, MODEL_IDENTIFIER};

/// Value reference of the independent variable `time` (s).
pub const TIME_VR: u32 = 999;

/// The FMI 3.0 type of a scalar of the table.
pub fn fmi3_type(v: &Var) -> &'static str {
    match v.ty {
        VarType::Real => "Float64",
        VarType::Integer if v.is_structural() => "UInt64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
    }
}

fn causality(v: &Var) -> &'static str {
    if v.is_structural() {
        "structuralParameter"
    } else {
        v.causality.as_str()
    }
}

fn description_with(token: &str) -> Result<String> {
    let scene = default_scene()?;
    let name = default_scene_name();
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{MODEL_IDENTIFIER}\"\n  \
         instantiationToken=\"{token}\"\n  description=\"{}\"\n  version=\"{}\" \
         generationTool=\"weirsph {}\" variableNamingConvention=\"flat\">\n",
        xml_escape(&format!(
            "2-D SPH flow over a sharp-crested weir, with the plate loads (default scene: {name})"
        )),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
    ));
    x.push_str(&format!(
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\"\n    \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\"\n    \
         canSerializeFMUState=\"true\" providesDirectionalDerivatives=\"false\"\n    \
         providesAdjointDerivatives=\"false\" canHandleVariableCommunicationStepSize=\"true\"\n    \
         maxOutputDerivativeOrder=\"0\" providesIntermediateUpdate=\"false\"\n    \
         mightReturnEarlyFromDoStep=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\"\n    \
         hasEventMode=\"false\"/>\n"
    ));
    let mut units = UNITS.to_vec();
    units.push(("s", [0, 0, 1]));
    x.push_str(&units_categories_experiment(&units));
    x.push_str("  <ModelVariables>\n");
    x.push_str(&format!(
        "    <Float64 name=\"time\" valueReference=\"{TIME_VR}\" causality=\"independent\" \
         variability=\"continuous\" unit=\"s\" description=\"Simulation time\"/>\n"
    ));
    for v in VARIABLES {
        let ty = fmi3_type(v);
        let mut attrs = format!(
            "name=\"{}\" valueReference=\"{}\" causality=\"{}\" variability=\"{}\"",
            v.name,
            v.vr,
            causality(v),
            v.variability.as_str()
        );
        if let Some(u) = v.unit {
            attrs.push_str(&format!(" unit=\"{}\"", xml_escape(u)));
        }
        let num = |f: f64| match v.ty {
            VarType::Integer => format!("{}", f as i64),
            _ => format!("{f:?}"),
        };
        let (min, max) = v.range(&scene);
        for (k, b) in [("min", min), ("max", max)] {
            if let Some(b) = b {
                attrs.push_str(&format!(" {k}=\"{}\"", num(b)));
            }
        }
        let start = v.start(&scene, name).map(|s| xml_escape(&s.to_xml()));
        let description = format!(" description=\"{}\"", xml_escape(v.description));
        x.push_str(&match (v.ty, start) {
            (VarType::String, Some(s)) => format!(
                "    <{ty} {attrs}{description}>\n      <Start value=\"{s}\"/>\n    </{ty}>\n"
            ),
            (_, Some(s)) => format!("    <{ty} {attrs} start=\"{s}\"{description}/>\n"),
            (_, None) => format!("    <{ty} {attrs}{description}/>\n"),
        });
    }
    for a in ARRAYS {
        let size = VARIABLES
            .iter()
            .find(|v| v.role == a.size)
            .map_or(0, |v| v.vr);
        x.push_str(&format!(
            "    <Float64 name=\"{}\" valueReference=\"{}\" causality=\"{}\" variability=\"{}\" \
             unit=\"{}\" description=\"{}\">\n      <Dimension valueReference=\"{size}\"/>\n    \
             </Float64>\n",
            a.name,
            a.vr,
            a.causality.as_str(),
            a.variability.as_str(),
            a.unit,
            xml_escape(a.description)
        ));
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let outputs = || {
        VARIABLES
            .iter()
            .map(|v| (v.vr, v.causality))
            .chain(ARRAYS.iter().map(|a| (a.vr, a.causality)))
    };
    for (vr, _) in outputs().filter(|(_, c)| *c == Causality::Output) {
        x.push_str(&format!("    <Output valueReference=\"{vr}\"/>\n"));
    }
    for (vr, _) in
        outputs().filter(|(_, c)| matches!(c, Causality::Output | Causality::CalculatedParameter))
    {
        x.push_str(&format!("    <InitialUnknown valueReference=\"{vr}\"/>\n"));
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(x)
}

/// The instantiation token: a 128-bit hash of the description without it.
pub fn instantiation_token() -> Result<String> {
    Ok(token_of(&description_with(GUID_PLACEHOLDER)?))
}

/// The complete FMI 3.0 `modelDescription.xml`.
pub fn model_description_xml() -> Result<String> {
    description_with(&instantiation_token()?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffi::model_description::guid;

    #[test]
    fn the_fmi3_description_declares_every_variable_and_the_array_dimensions() {
        let x = model_description_xml().unwrap();
        let t = instantiation_token().unwrap();
        assert_ne!(t, guid().unwrap(), "FMI 2.0 and 3.0 tokens differ");
        assert!(x.contains(&format!("instantiationToken=\"{t}\"")));
        for v in VARIABLES {
            assert!(x.contains(&format!("name=\"{}\" valueReference=\"{}\"", v.name, v.vr)));
        }
        assert_eq!(x.matches("causality=\"independent\"").count(), 1);
        assert_eq!(x.matches("causality=\"structuralParameter\"").count(), 2);
        assert!(x.contains("<UInt64 name=\"n_face\" valueReference=\"500\""));
        assert_eq!(x.matches("<Dimension valueReference=\"500\"/>").count(), 2);
        assert_eq!(x.matches("<Dimension valueReference=\"501\"/>").count(), 2);
        assert!(x.contains("<Output valueReference=\"150\"/>"));
        assert!(x.contains("<Output valueReference=\"112\"/>"));
        assert!(x.contains("<Start value=\""));
        assert_eq!(x, model_description_xml().unwrap());
    }
}
