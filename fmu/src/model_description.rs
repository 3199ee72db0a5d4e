//! `modelDescription.xml` generated from the variable table ([`crate::vars::VARIABLES`]),
//! and the GUID derived from it (docs/fmu.md, "Variables").
//!
//! The GUID is a 128-bit hash of the XML written with an empty `guid` attribute, so any change of
//! the interface (a name, a unit, a start value, a description) gives a new GUID, and a host that
//! pairs an old modelDescription.xml with a new binary is refused at fmi2Instantiate.
//!
//! The `generationDateAndTime` attribute is the one part that is not the interface: it is added
//! when an `.fmu` is written ([`model_description_xml_generated_at`]), is left out of the text the
//! GUID hashes, and is absent from [`model_description_xml`] (the checked-in
//! `modelDescription/modelDescription.xml`), so the GUID and that file stay the same from one
//! packaging to the next.

use crate::checksum::{fnv1a, fnv1a_from};
use crate::shell::logging::LOG_CATEGORIES;
use crate::shell::scalar::{Causality, Kind, Start};
use crate::vars::{UNITS, VARIABLES};
use std::fmt::Write;
use std::sync::OnceLock;

/// `stepSize` of the DefaultExperiment (s).
pub const DEFAULT_STEP_SIZE: f64 = 0.01;

/// The FMI model identifier (`binaries/linux64/TunedLiquidDamper.so`).
pub const MODEL_IDENTIFIER: &str = "TunedLiquidDamper";

/// XML-escape an attribute value.
fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            _ => o.push(c),
        }
    }
    o
}

/// Shortest round-tripping decimal form of a Real start value.
fn real(x: f64) -> String {
    format!("{x:?}")
}

/// The XML with the given `guid` attribute and, if given, a `generationDateAndTime` attribute.
fn xml_with_guid(guid: &str, generated_at: Option<&str>) -> String {
    let mut x = String::new();
    let w = &mut x;
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{MODEL_IDENTIFIER}" guid="{guid}" description="{}" generationTool="tld-fmu {}"{} version="{}" license="MIT OR Apache-2.0" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        esc("Tuned liquid damper: 2-D explicit ISPH sloshing tank with damping screens (base acceleration in, liquid force and wave heights out)"),
        env!("CARGO_PKG_VERSION"),
        generated_at
            .map(|d| format!(r#" generationDateAndTime="{}""#, esc(d)))
            .unwrap_or_default(),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        w,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#
    );
    let _ = writeln!(w, "  <UnitDefinitions>");
    for (name, [kg, m, s]) in UNITS {
        let mut base = String::new();
        for (k, e) in [("kg", kg), ("m", m), ("s", s)] {
            if *e != 0 {
                let _ = write!(base, r#" {k}="{e}""#);
            }
        }
        let _ = writeln!(w, r#"    <Unit name="{}">"#, esc(name));
        let _ = writeln!(w, r#"      <BaseUnit{base}/>"#);
        let _ = writeln!(w, "    </Unit>");
    }
    let _ = writeln!(w, "  </UnitDefinitions>");
    let _ = writeln!(w, "  <LogCategories>");
    for (name, desc) in LOG_CATEGORIES {
        let _ = writeln!(
            w,
            r#"    <Category name="{name}" description="{}"/>"#,
            esc(desc)
        );
    }
    let _ = writeln!(w, "  </LogCategories>");
    let _ = writeln!(
        w,
        r#"  <DefaultExperiment startTime="0.0" stopTime="2.0" stepSize="{}"/>"#,
        real(DEFAULT_STEP_SIZE)
    );
    let _ = writeln!(w, "  <ModelVariables>");
    for (i, v) in VARIABLES.iter().enumerate() {
        let (causality, variability, initial) = match v.causality {
            Causality::Input => ("input", "continuous", None),
            Causality::Output => ("output", "continuous", Some("calculated")),
            Causality::Parameter => ("parameter", "fixed", Some("exact")),
        };
        let _ = writeln!(w, "    <!-- index {} -->", i + 1);
        let _ = writeln!(
            w,
            r#"    <ScalarVariable name="{}" valueReference="{i}" description="{}" causality="{causality}" variability="{variability}"{}>"#,
            esc(v.name),
            esc(v.description),
            initial
                .map(|s| format!(r#" initial="{s}""#))
                .unwrap_or_default(),
        );
        let unit = v
            .unit
            .map(|u| format!(r#" unit="{}""#, esc(u)))
            .unwrap_or_default();
        let start = match v.start {
            Start::Real(x) => format!(r#" start="{}""#, real(x)),
            Start::Boolean(b) => format!(r#" start="{b}""#),
            Start::Str(s) => format!(r#" start="{}""#, esc(s)),
            Start::None => String::new(),
        };
        let elem = match v.kind {
            Kind::Real => format!("<Real{unit}{start}/>"),
            Kind::Boolean => format!("<Boolean{start}/>"),
            Kind::String => format!("<String{start}/>"),
        };
        let _ = writeln!(w, "      {elem}");
        let _ = writeln!(w, "    </ScalarVariable>");
    }
    let _ = writeln!(w, "  </ModelVariables>");
    let _ = writeln!(w, "  <ModelStructure>");
    let unknown = |w: &mut String, i: usize, deps: &[usize]| {
        let idx: Vec<String> = deps.iter().map(|d| (d + 1).to_string()).collect();
        let kinds: Vec<&str> = deps.iter().map(|_| "dependent").collect();
        if idx.is_empty() {
            let _ = writeln!(w, r#"      <Unknown index="{}" dependencies=""/>"#, i + 1);
        } else {
            let _ = writeln!(
                w,
                r#"      <Unknown index="{}" dependencies="{}" dependenciesKind="{}"/>"#,
                i + 1,
                idx.join(" "),
                kinds.join(" ")
            );
        }
    };
    let direct = |v: &crate::shell::scalar::Var<_>| -> Vec<usize> {
        v.depends_on.iter().map(|&d| d as usize).collect()
    };
    let _ = writeln!(w, "    <Outputs>");
    for (i, v) in VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
    {
        unknown(w, i, &direct(v));
    }
    let _ = writeln!(w, "    </Outputs>");
    // At initialization every output is computed from the parameters alone (the scene at rest).
    let params: Vec<usize> = VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Parameter)
        .map(|(i, _)| i)
        .collect();
    let _ = writeln!(w, "    <InitialUnknowns>");
    for (i, v) in VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
    {
        let deps: Vec<usize> = direct(v)
            .into_iter()
            .chain(params.iter().copied())
            .collect();
        unknown(w, i, &deps);
    }
    let _ = writeln!(w, "    </InitialUnknowns>");
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

/// 128-bit content hash formatted as a GUID `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`.
fn guid_of(text: &str) -> String {
    let a = fnv1a(text.as_bytes());
    let b = fnv1a_from(text.as_bytes(), a ^ 0x9e37_79b9_7f4a_7c15);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

struct Generated {
    guid: String,
    xml: String,
}

fn generated() -> &'static Generated {
    static G: OnceLock<Generated> = OnceLock::new();
    G.get_or_init(|| {
        let guid = guid_of(&xml_with_guid("", None));
        let xml = xml_with_guid(&guid, None);
        Generated { guid, xml }
    })
}

/// The GUID of this build: a hash of the generated model description (written with an empty GUID).
pub fn guid() -> &'static str {
    &generated().guid
}

/// The complete `modelDescription.xml` text, generated from the variable table, without a
/// `generationDateAndTime` (the text of the checked-in file).
pub fn model_description_xml() -> &'static str {
    &generated().xml
}

/// [`model_description_xml`] with `generationDateAndTime="{date_time}"` (an `xs:dateTime` such as
/// `2024-05-01T12:00:00Z`): the text written into an `.fmu`. Same GUID.
pub fn model_description_xml_generated_at(date_time: &str) -> String {
    xml_with_guid(guid(), Some(date_time))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_is_stable_and_in_xml() {
        let g = guid();
        assert_eq!(g.len(), 38);
        assert!(model_description_xml().contains(&format!("guid=\"{g}\"")));
        assert_ne!(guid_of("a"), guid_of("b"));
    }

    #[test]
    fn generation_date_is_one_attribute_outside_the_guid() {
        let dated = model_description_xml_generated_at("2024-05-01T12:00:00Z");
        let attr = r#" generationDateAndTime="2024-05-01T12:00:00Z""#;
        assert!(dated.contains(&format!(
            r#"generationTool="tld-fmu {}"{attr} "#,
            env!("CARGO_PKG_VERSION")
        )));
        assert_eq!(dated.replacen(attr, "", 1), model_description_xml());
        assert!(!model_description_xml().contains("generationDateAndTime"));
    }
}
