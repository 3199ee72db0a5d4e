//! The checked-in `modelDescription/` files must equal what the variable table generates
//! (docs/fmu.md), and the packaged `modelDescription.xml` must be the checked-in one plus its
//! `generationDateAndTime`. Regenerate with
//! `cargo run --release -p tld-package -- --update-model-description`.

use tld_package::checked_in_files;

mod fmu_support;

#[test]
fn checked_in_model_description_is_current() {
    for (path, generated) in checked_in_files()
        .into_iter()
        .filter(|(p, _)| p.extension().is_some_and(|e| e == "xml"))
    {
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            on_disk == generated,
            "{} is stale: regenerate it with `cargo run --release -p tld-package -- --update-model-description`",
            path.display()
        );
    }
}

/// The packaged modelDescription.xml carries `generationDateAndTime` (an `xs:dateTime` in UTC,
/// `YYYY-MM-DDThh:mm:ssZ`), and without that attribute it is the checked-in file (same GUID).
#[test]
fn packaged_model_description_is_the_checked_in_one_dated() {
    let packaged = String::from_utf8(fmu_support::fmu_entry("modelDescription.xml")).unwrap();
    let key = " generationDateAndTime=\"";
    let start = packaged
        .find(key)
        .expect("generationDateAndTime in the packaged XML")
        + key.len();
    let len = packaged[start..].find('"').expect("closing quote");
    let date = &packaged[start..start + len];
    let shape_ok = date.len() == 20
        && date.char_indices().all(|(i, c)| match i {
            4 | 7 => c == '-',
            10 => c == 'T',
            13 | 16 => c == ':',
            19 => c == 'Z',
            _ => c.is_ascii_digit(),
        });
    assert!(shape_ok, "generationDateAndTime = {date:?}");
    let undated = packaged.replacen(&format!("{key}{date}\""), "", 1);
    let checked_in = tld_package::workspace_root().join("modelDescription/modelDescription.xml");
    assert!(
        undated == std::fs::read_to_string(&checked_in).unwrap_or_default(),
        "the packaged modelDescription.xml without its date differs from {}",
        checked_in.display()
    );
}

/// The checked-in default scene must describe `Scene::t3_with_screens()`; compared as a parsed
/// scene, so new solver fields with defaults do not make it stale.
#[test]
fn checked_in_default_scene_is_the_fmu_default() {
    let path = tld_package::workspace_root().join("modelDescription/resources/default_scene.toml");
    let scene = tld_solver::Scene::from_file(&path).expect("default scene parses");
    assert!(
        scene == tld_solver::Scene::t3_with_screens(),
        "{} differs from Scene::t3_with_screens(): regenerate it with `cargo run --release -p tld-package -- --update-model-description`",
        path.display()
    );
}

#[test]
fn model_description_declares_the_contract() {
    let xml = TunedLiquidDamper::model_description_xml();
    for name in [
        "ax",
        "az",
        "Fx",
        "Fz",
        "eta_left",
        "eta_center",
        "eta_right",
        "fluid_inside",
        "L",
        "b",
        "h",
        "H",
        "ceiling",
        "screens",
        "Cl",
        "Cm",
        "dp",
        "h_dp",
        "dt",
        "rho",
        "nu",
        "g",
        "scene",
        "preset",
    ] {
        assert!(xml.contains(&format!("name=\"{name}\"")), "{name} missing");
    }
    for flag in [
        "canGetAndSetFMUstate=\"true\"",
        "canSerializeFMUstate=\"true\"",
        "canHandleVariableCommunicationStepSize=\"true\"",
    ] {
        assert!(xml.contains(flag), "{flag} missing");
    }
    // No direct feedthrough: Fx (index 3) and Fz (index 4) are those of the last completed
    // internal step, at initialization those of the liquid at rest (parameters only).
    assert!(xml.contains(r#"<Unknown index="3" dependencies=""/>"#));
    assert!(xml.contains(r#"<Unknown index="4" dependencies=""/>"#));
    assert!(!xml.contains(r#"dependencies="1 "#));
    assert!(xml.contains(&format!("guid=\"{}\"", TunedLiquidDamper::guid())));
}
