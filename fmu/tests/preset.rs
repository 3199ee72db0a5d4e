//! The accuracy presets through the FMU's `preset` parameter (docs/fmu.md, "Parameter
//! precedence"): `accurate` selects the converged pressure scheme at dp = 7 mm, dt = 2 ms, and the
//! instance starts from the equilibrium start with its wave heights at zero.

use TunedLiquidDamper::instance::Instance;
use TunedLiquidDamper::vars::vr_of;

#[test]
fn accurate_preset_through_the_preset_parameter() {
    let mut i = Instance::new("accurate", None, None, false);
    i.set_string(&[vr_of("preset")], &["accurate".into()])
        .unwrap();
    // the host's dp and dt are overridden by the preset
    i.set_real(&[vr_of("dp"), vr_of("dt")], &[0.01, 1e-3])
        .unwrap();
    let scene = i.resolve_scene().unwrap();
    assert_eq!(
        scene.numerics.pressure,
        tld_solver::PressureScheme::Converged
    );
    assert_eq!(scene.numerics.density, tld_solver::DensityOption::Summation);
    i.enter_initialization().unwrap();
    i.exit_initialization().unwrap();
    let mut p = [0.0; 2];
    i.get_real(&[vr_of("dp"), vr_of("dt")], &mut p).unwrap();
    assert_eq!(p, [0.007, 2e-3], "effective dp, dt read back");
    let vrs = ["Fx", "Fz", "eta_left", "eta_center", "eta_right"].map(vr_of);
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
    let mut i = Instance::new("unknown", None, None, false);
    i.set_string(&[vr_of("preset")], &["precise".into()])
        .unwrap();
    let e = i.resolve_scene().unwrap_err();
    assert!(e.contains("draft, standard, fine, accurate"), "{e}");
}
