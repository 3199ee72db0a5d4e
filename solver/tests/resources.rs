//! Resource bounds (`tld_solver::bounds`): a scene that asks for more than the bounds is
//! refused by validation, every problem at once, each naming the field, the value and the
//! bound; a state or a step that would put a particle far outside the tank is an error, never
//! an allocation sized by that particle; `fluid_inside` counts what is inside the tank's walls.

use tld_solver::{BaseAccel, Scene, Solver, SolverState};

/// Coarse T3 tank: these tests check bounds and errors, not accuracy.
fn coarse() -> Scene {
    let mut s = Scene::t3_with_screens();
    s.numerics.dp = 0.014;
    s.numerics.dt = 1e-3;
    s
}

/// The problems of a scene as "field: reason" lines.
fn problems(s: &Scene) -> Vec<String> {
    match s.validate() {
        Ok(()) => Vec::new(),
        Err(e) => {
            e.0.iter()
                .map(|p| format!("{}: {}", p.field, p.reason))
                .collect()
        }
    }
}

fn assert_problem(p: &[String], field: &str, needles: &[&str]) {
    let hit = p
        .iter()
        .any(|l| l.starts_with(&format!("{field}: ")) && needles.iter().all(|n| l.contains(n)));
    assert!(hit, "no problem '{field}: …{needles:?}…' in {p:#?}");
}

#[test]
fn oversized_scenes_are_refused_naming_the_field_the_value_and_the_bound() {
    let mut long = Scene::default();
    long.tank.length = 1.0e4;
    let p = problems(&long);
    assert_problem(
        &p,
        "numerics.dp",
        &["tank.length = 10000 m", "fluid particles", "1e6"],
    );
    assert_problem(&p, "numerics.dp", &["neighbour grid", "cells"]);

    let mut fine = Scene::default();
    fine.numerics.dp = 1e-4;
    fine.numerics.dt = 1e-6;
    assert_problem(
        &problems(&fine),
        "numerics.dp",
        &["numerics.dp = 0.0001 m", "1e6"],
    );

    let mut layers = Scene::default();
    layers.walls.layers = 100_000_000;
    assert_problem(
        &problems(&layers),
        "walls.layers",
        &["100000000", "bound of 8"],
    );

    let mut tall = Scene::default();
    tall.tank.height = 1.0e4;
    assert_problem(&problems(&tall), "numerics.dp", &["wall particles", "1e6"]);

    let mut crowded = Scene::t3_with_screens();
    crowded.screens = (1..=40)
        .map(|k| tld_solver::Screen {
            x: k as f64 / 41.0,
            ..Default::default()
        })
        .collect();
    crowded.probes.x = vec![0.5; 101];
    let p = problems(&crowded);
    assert_problem(&p, "screens", &["40 screens", "bound of 32"]);
    assert_problem(&p, "probes.x", &["101 probes", "bound of 100"]);

    let mut settle = Scene::default();
    settle.numerics.dt = 1e-7;
    settle.initial.settle = Some(60.0);
    assert_problem(
        &problems(&settle),
        "initial.settle",
        &["particle steps", "1e9"],
    );

    // all at once
    let mut all = long.clone();
    all.walls.layers = 100_000_000;
    all.probes.x = vec![0.5; 101];
    let p = problems(&all);
    assert_problem(&p, "walls.layers", &["bound of 8"]);
    assert_problem(&p, "probes.x", &["bound of 100"]);

    // the bounds leave the presets and the validation tanks far inside
    for preset in ["draft", "standard", "fine"] {
        let mut s = Scene::t3_with_screens();
        s.numerics.preset = Some(preset.into());
        assert!(problems(&s.resolved().unwrap()).is_empty());
    }
}

#[test]
fn duplicate_and_unresolvable_screens_are_refused() {
    let mut s = coarse();
    s.screens[1].x = 0.4;
    assert_problem(
        &problems(&s),
        "screens[1].x",
        &["screens[0]", "0.4 L", "double the loss"],
    );
    // closer than one particle spacing dp = 14 mm: 5 mm apart
    s.screens[1].x = 0.4 + 0.005 / s.tank.length;
    assert_problem(
        &problems(&s),
        "screens[1].x",
        &["within one particle spacing"],
    );
    // two particle spacings apart is two screens
    s.screens[1].x = 0.4 + 0.028 / s.tank.length;
    assert!(problems(&s).is_empty(), "{:?}", problems(&s));
}

/// Byte offset of the first fluid x position in `SolverState::to_bytes` (magic, five u64
/// words, time, four forces, four domain bounds).
const X0: usize = 8 + 5 * 8 + 8 + 4 * 8 + 4 * 8;

fn set_f64(b: &mut [u8], off: usize, v: f64) {
    b[off..off + 8].copy_from_slice(&v.to_le_bytes());
}

#[test]
fn a_state_with_a_particle_far_outside_the_tank_is_refused() {
    let mut s = Solver::new(&coarse()).unwrap();
    s.advance(0.01, BaseAccel { ax: 0.5, az: 0.0 }).unwrap();
    let bytes = s.state().to_bytes();
    let n = s.n_fluid();
    for (array, value) in [(0, 1e9), (1, -1e9), (5, 1e300), (7, f64::NAN)] {
        let mut bad = bytes.clone();
        set_f64(&mut bad, X0 + 8 * (array * n + 3), value);
        let e = SolverState::from_bytes(&bad).unwrap_err();
        assert!(e.contains("particle 3"), "{e}");
    }
    let mut bad = bytes.clone();
    set_f64(&mut bad, 48, f64::NAN);
    assert!(SolverState::from_bytes(&bad).unwrap_err().contains("time"));
    // a state of another tank is refused on restore
    let mut other = coarse();
    other.numerics.h_dp = 1.5; // the same particles, another domain margin
    let mut o = Solver::new(&other).unwrap();
    let e = o.set_state(&s.state()).unwrap_err();
    assert!(e.contains("domain"), "{e}");
    // a negative pressure (array 4) is a state of the converged scheme, not of the explicit one
    let mut negative = bytes.clone();
    set_f64(&mut negative, X0 + 8 * (4 * n + 3), -1.0);
    let st = SolverState::from_bytes(&negative).unwrap();
    let e = s.set_state(&st).unwrap_err();
    assert!(e.contains("particle 3") && e.contains("explicit"), "{e}");
    // the intact state restores
    let st = SolverState::from_bytes(&bytes).unwrap();
    s.set_state(&st).unwrap();
}

/// The converged scheme's pressure is the PPE's solution, not clipped: a state with a negative
/// pressure is one of its own and restores (as the step refinement does after a splash: the
/// `accurate` soak at sigma_F = 300 N stopped at t = 24.5 s with "restoring the start of the
/// step: the pressure of particle 46 is -44.6 Pa" when the restore required P >= 0).
#[test]
fn a_converged_state_with_a_negative_pressure_restores() {
    let mut sc = coarse();
    sc.numerics.pressure = tld_solver::PressureScheme::Converged;
    let mut s = Solver::new(&sc).unwrap();
    s.advance(0.01, BaseAccel { ax: 0.5, az: 0.0 }).unwrap();
    let n = s.n_fluid();
    let mut bytes = s.state().to_bytes();
    set_f64(&mut bytes, X0 + 8 * (4 * n + 3), -44.6);
    s.set_state(&SolverState::from_bytes(&bytes).unwrap())
        .unwrap();
    assert_eq!(s.pressures()[3], -44.6);
    s.advance(0.01, BaseAccel::default()).unwrap();
}

#[test]
fn a_particle_thrown_far_outside_the_tank_ends_the_step_with_an_error() {
    let mut s = Solver::new(&coarse()).unwrap();
    let n = s.n_fluid();
    // particle 3 at 1e9 m/s: its predicted position is 1e6 m away (the neighbour grid over the
    // particles' bounding box would need ~1e16 cells)
    let mut bytes = s.state().to_bytes();
    set_f64(&mut bytes, X0 + 8 * (2 * n + 3), 1e9);
    s.set_state(&SolverState::from_bytes(&bytes).unwrap())
        .unwrap();
    let e = s.advance(1e-3, BaseAccel::default()).unwrap_err();
    assert!(e.message.contains("outside the simulated domain"), "{e}");
    // the solver is still usable: a restore and a step
    let mut fresh = Solver::new(&coarse()).unwrap();
    s.set_state(&fresh.state()).unwrap();
    s.advance(0.01, BaseAccel::default()).unwrap();
    fresh.advance(0.01, BaseAccel::default()).unwrap();
    assert_eq!(s.force(), fresh.force());
}

/// An open tank shaken down at 2 g: the liquid falls up out of it at g relative to the tank,
/// z(t) = z0 + g t^2 / 2. At 0.2 s it has risen 0.20 m (top 0.32 m < H = 0.42 m: all inside);
/// at 0.45 s 0.99 m (bottom above H: all outside the tank, `fluid_inside` = 0).
#[test]
fn fluid_inside_counts_what_is_inside_the_walls_below_their_top() {
    let mut sc = coarse();
    sc.screens.clear();
    let mut s = Solver::new(&sc).unwrap();
    let a = BaseAccel {
        ax: 0.0,
        az: -2.0 * sc.liquid.g,
    };
    let mut t = 0.0;
    let mut at = |s: &mut Solver, stop: f64| {
        while t < stop - 1e-9 {
            s.advance(0.01, a).unwrap();
            t += 0.01;
        }
        let (_, z) = s.positions();
        let lowest = z.iter().copied().fold(f64::INFINITY, f64::min);
        (s.fluid_inside(), lowest)
    };
    let (inside, _) = at(&mut s, 0.2);
    assert_eq!(inside, 1.0, "at 0.2 s the liquid is still in the tank");
    let (inside, lowest) = at(&mut s, 0.45);
    let g = sc.liquid.g;
    assert!(
        lowest > sc.tank.height && (lowest - (0.5 * g * 0.45 * 0.45)).abs() < 0.02,
        "at 0.45 s the liquid bottom rose by g t^2 / 2 = {:.3} m: lowest particle at {lowest:.3} m",
        0.5 * g * 0.45 * 0.45
    );
    assert_eq!(
        inside, 0.0,
        "at 0.45 s all the liquid is above the open tank"
    );
}
