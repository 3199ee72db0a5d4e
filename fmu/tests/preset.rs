//! The accuracy presets through the FMU's `preset` parameter (docs/fmu.md, "Parameter
//! precedence"): `accurate` selects the converged pressure scheme at dp = 7 mm, dt = 2 ms, and the
//! instance starts from the equilibrium start with its wave heights at zero.

use TunedLiquidDamper::shell::logging::Logger;
use TunedLiquidDamper::shell::resources::Resources;
use TunedLiquidDamper::shell::scalar::TypedVr;
use TunedLiquidDamper::shell::values::Values;
use TunedLiquidDamper::tld_model::scene_of;
use TunedLiquidDamper::vars::{DP, DT, ETA_CENTER, ETA_LEFT, ETA_RIGHT, FX, FZ, PRESET, VARIABLES};
use TunedLiquidDamper::Component as Instance;

/// The scene of the start values with the host's `preset` and dp, dt.
fn scene_with(preset: &str, dp_dt: [f64; 2]) -> Result<tld_solver::Scene, String> {
    let mut v = Values::start(&VARIABLES);
    v.host_string(PRESET, preset);
    v.host_real(DP, dp_dt[0]);
    v.host_real(DT, dp_dt[1]);
    scene_of(
        &v,
        &Logger::new("preset", None, false),
        &Resources::default(),
    )
}

#[test]
fn accurate_preset_through_the_preset_parameter() {
    // the host's dp and dt are overridden by the preset
    let scene = scene_with("accurate", [0.01, 1e-3]).unwrap();
    assert_eq!(
        scene.numerics.pressure,
        tld_solver::PressureScheme::Converged
    );
    assert_eq!(scene.numerics.density, tld_solver::DensityOption::Summation);
    let mut i = Instance::new("accurate", None, None, false);
    i.set_string(&[PRESET.vr()], &["accurate".into()]).unwrap();
    i.set_real(&[DP.vr(), DT.vr()], &[0.01, 1e-3]).unwrap();
    i.enter_initialization().unwrap();
    i.exit_initialization().unwrap();
    let mut p = [0.0; 2];
    i.get_real(&[DP.vr(), DT.vr()], &mut p).unwrap();
    assert_eq!(p, [0.007, 2e-3], "effective dp, dt read back");
    let vrs = [FX, FZ, ETA_LEFT, ETA_CENTER, ETA_RIGHT].map(|v| v.vr());
    let mut out = [0.0; 5];
    i.get_real(&vrs, &mut out).unwrap();
    let weight = 1000.0 * 9.81 * 0.119 * 0.966 * 0.966;
    assert_eq!(out[0], 0.0);
    assert!((out[1] + weight).abs() < 1e-3 * weight, "Fz {}", out[1]);
    assert_eq!(&out[2..], &[0.0; 3], "probes zeroed at the still level");
    // 0.5 s at rest in steps of 0.1 s (25 converged steps of 2 ms each)
    for k in 0..5 {
        i.do_step(0.1 * k as f64, 0.1).unwrap();
    }
    i.get_real(&vrs, &mut out).unwrap();
    assert!((out[1] + weight).abs() < 0.01 * weight, "Fz {}", out[1]);
    for e in &out[2..] {
        assert!(e.abs() < 0.05 * 0.007, "a probe reads {e} m at rest");
    }
}

#[test]
fn unknown_preset_names_the_presets() {
    let e = scene_with("precise", [0.007, 5e-4]).unwrap_err();
    assert!(e.contains("draft, standard, fine, accurate"), "{e}");
}
