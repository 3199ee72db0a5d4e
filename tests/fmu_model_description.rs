//! The checked-in `modelDescription/` files must equal what the variable table generates
//! (DESIGN §1). Regenerate with
//! `cargo run --release -p tld-fmu --bin tld-fmu-package -- --update-model-description`.

use TunedLiquidDamper::package::checked_in_files;

#[test]
fn checked_in_model_description_is_current() {
    for (path, generated) in checked_in_files() {
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            on_disk == generated,
            "{} is stale: regenerate it with `cargo run --release -p tld-fmu --bin tld-fmu-package -- --update-model-description`",
            path.display()
        );
    }
}

#[test]
fn model_description_declares_the_contract() {
    let xml = TunedLiquidDamper::model_description_xml();
    for name in [
        "ax", "az", "Fx", "Fz", "eta_left", "eta_center", "eta_right", "fluid_inside", "L", "b", "h", "H", "ceiling", "screens", "Cl", "Cm",
        "dp", "h_dp", "dt", "rho", "nu", "g", "scene", "preset",
    ] {
        assert!(xml.contains(&format!("name=\"{name}\"")), "{name} missing");
    }
    for flag in ["canGetAndSetFMUstate=\"true\"", "canSerializeFMUstate=\"true\"", "canHandleVariableCommunicationStepSize=\"true\""] {
        assert!(xml.contains(flag), "{flag} missing");
    }
    // Fx (index 3) and Fz (index 4) depend on ax (1) and az (2).
    assert!(xml.contains(r#"<Unknown index="3" dependencies="1 2""#));
    assert!(xml.contains(r#"<Unknown index="4" dependencies="1 2""#));
    assert!(xml.contains(&format!("guid=\"{}\"", TunedLiquidDamper::guid())));
}
