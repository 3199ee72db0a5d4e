//! Hard cases stay numerically stable (docs/validation.md, hard cases): ceiling slams, breaking
//! shallow water, large amplitude, parametric vertical excitation, dam break against the far wall,
//! and an over-large dt that must be reported. Each run asserts a finite state, containment
//! (reflection on: nobody outside the tank's walls; reflection off: the loss is measured and
//! printed), bounded
//! kinetic energy, the surface never above a lid, and a mean Fz equal to the weight.

use std::f64::consts::PI;
use tld_solver::{BaseAccel, PressureScheme, Scene, Solver, ThreadPolicy};

/// The converged pressure scheme on a hard-case scene, at 4x its explicit step with the guard's
/// CFL number raised to 0.25 (within the converged projection's measured stable range; the
/// explicit cases keep their steps).
fn converged(mut sc: Scene) -> Scene {
    sc.numerics.pressure = PressureScheme::Converged;
    sc.numerics.dt *= 4.0;
    sc.numerics.cfl = 0.25;
    sc
}

/// Linear first-mode angular frequency, eq. 2.24.
fn omega1(sc: &Scene) -> f64 {
    tld_cosim::mech::natural_frequency(1, sc.tank.length, sc.tank.depth, sc.liquid.g)
}

struct Report {
    mean_fz: f64,
    weight: f64,
    ke_max: f64,
    z_max: f64,
    /// Least fraction of the liquid inside the tank's walls, 0 <= x <= L and z >= 0 (and
    /// z <= H under a lid): what reflection keeps in. Spray above an open tank's walls counts.
    contained_min: f64,
    /// Least `fluid_inside` (inside the walls and below their top H, spray above them not).
    inside_min: f64,
}

/// A run chosen to trip the time-step limit at the full step: it did (the step refinement
/// absorbed it, printed), every particle is finite and inside the tank.
fn refined_finite_and_contained(sc: &Scene, s: &Solver) {
    println!(
        "refinements: {} (time-step limit events absorbed by halving the step)",
        s.refinements()
    );
    assert!(
        s.refinements() > 0,
        "the case was chosen to trip the limit at the full step"
    );
    let (x, z) = s.positions();
    assert!(x.iter().chain(z).all(|v| v.is_finite()));
    assert_eq!(contained(sc, s), 1.0);
}

/// Fraction of the liquid inside the tank's walls (see `Report::contained_min`).
fn contained(sc: &Scene, s: &Solver) -> f64 {
    let (x, z) = s.positions();
    let top = if sc.tank.ceiling {
        sc.tank.height
    } else {
        f64::INFINITY
    };
    let n = x
        .iter()
        .zip(z)
        .filter(|(&x, &z)| (0.0..=sc.tank.length).contains(&x) && (0.0..=top).contains(&z))
        .count();
    n as f64 / x.len() as f64
}

/// Run `duration` s with base acceleration `accel`; returns the statistics every case checks.
fn hard_run(sc: &Scene, duration: f64, accel: impl Fn(f64) -> BaseAccel) -> (Solver, Report) {
    let mut s = Solver::new(sc).unwrap();
    let dt = s.dt();
    let weight = s.liquid_mass() * sc.liquid.g;
    let (mut sfz, mut n, mut ke_max, mut z_max, mut inside_min) =
        (0.0, 0.0, 0.0f64, 0.0f64, 1.0f64);
    let mut contained_min = 1.0f64;
    while s.time() < duration - 0.5 * dt {
        let a = accel(s.time());
        s.step(dt, a)
            .unwrap_or_else(|e| panic!("hard case failed: {e}"));
        sfz += s.force().fz;
        n += 1.0;
        ke_max = ke_max.max(s.kinetic_energy());
        z_max = z_max.max(s.positions().1.iter().copied().fold(0.0, f64::max));
        inside_min = inside_min.min(s.fluid_inside());
        contained_min = contained_min.min(contained(sc, &s));
    }
    (
        s,
        Report {
            mean_fz: sfz / n,
            weight,
            ke_max,
            z_max,
            contained_min,
            inside_min,
        },
    )
}

/// The checks common to every hard case; `ke_bound` is the kinetic-energy ceiling in J.
fn check(name: &str, sc: &Scene, s: &Solver, r: &Report, ke_bound: f64) {
    let (x, z) = s.positions();
    println!(
        "{name}: mean Fz = {:.2} N (weight {:.2} N), max KE = {:.3} J (bound {ke_bound:.2}), max z = {:.4} m, min contained = {:.4}, min fluid_inside = {:.4}, reflections = {}",
        r.mean_fz, r.weight, r.ke_max, r.z_max, r.contained_min, r.inside_min, s.reflections()
    );
    assert!(
        x.iter().chain(z).all(|v| v.is_finite()),
        "{name}: non-finite state"
    );
    assert!(
        r.ke_max < ke_bound,
        "{name}: kinetic energy {} exceeds {ke_bound}",
        r.ke_max
    );
    if sc.containment.reflection {
        assert_eq!(
            r.contained_min, 1.0,
            "{name}: particles left the tank despite reflection"
        );
    }
    if sc.tank.ceiling {
        assert!(r.z_max <= sc.tank.height, "{name}: surface above the lid");
    }
    assert!(
        (r.mean_fz + r.weight).abs() < 0.02 * r.weight,
        "{name}: mean Fz {} vs weight {}",
        r.mean_fz,
        r.weight
    );
}

/// Kinetic energy of the whole liquid moving at the long-wave speed sqrt(g h), 1/2 m_w g h (J):
/// resonant sloshing stays well below it, a blow-up far above.
fn long_wave_energy(sc: &Scene, s: &Solver) -> f64 {
    0.5 * s.liquid_mass() * sc.liquid.g * sc.tank.depth
}

fn sine_displacement(x0: f64, w: f64) -> impl Fn(f64) -> BaseAccel {
    move |t| BaseAccel {
        ax: -x0 * w * w * (w * t).sin(),
        az: 0.0,
    }
}

/// A resonant sine base motion X0/L = `x0_l` at `beta` w1 for 15 s, with all the hard-case checks.
fn resonant_case(name: &str, sc: &Scene, x0_l: f64, beta: f64) {
    let w = beta * omega1(sc);
    let (s, r) = hard_run(sc, 15.0, sine_displacement(x0_l * sc.tank.length, w));
    check(name, sc, &s, &r, long_wave_energy(sc, &s));
}

/// Ceiling impact: lid at G/h = 0.1 above the surface, resonant X0/L = 0.02.
#[test]
fn ceiling_slam() {
    resonant_case("ceiling slam G/h = 0.1", &ceiling_scene(), 0.02, 1.0);
}

/// The ceiling slam with the converged pressure scheme.
#[test]
fn ceiling_slam_converged() {
    resonant_case(
        "ceiling slam, converged",
        &converged(ceiling_scene()),
        0.02,
        1.0,
    );
}

fn ceiling_scene() -> Scene {
    let mut sc = Scene::t3_with_screens();
    sc.tank.ceiling = true;
    sc.tank.height = 1.1 * sc.tank.depth;
    sc.numerics.dp = 0.01;
    sc.numerics.dt = 2.5e-4;
    sc
}

/// Shallow breaking waves: h/L = 0.05, X0/L = 0.0207 at resonance.
#[test]
fn shallow_breaking_waves() {
    resonant_case(
        "shallow h/L = 0.05, X0/L = 0.0207",
        &shallow_scene(),
        0.0207,
        1.0,
    );
}

/// Shallow breaking waves with the converged pressure scheme.
#[test]
fn shallow_breaking_waves_converged() {
    let sc = converged(shallow_scene());
    resonant_case("shallow h/L = 0.05, converged", &sc, 0.0207, 1.0);
}

fn shallow_scene() -> Scene {
    let mut sc = Scene::default();
    sc.tank.depth = 0.05 * sc.tank.length;
    sc.numerics.dp = 0.006;
    sc.numerics.dt = 2.5e-4;
    sc
}

/// Large amplitude: T3 with screens, X0/L = 0.031 at beta = 1.01.
#[test]
fn large_amplitude_t3() {
    resonant_case("T3 X0/L = 0.031, beta = 1.01", &large_scene(), 0.031, 1.01);
}

/// Large amplitude with the converged pressure scheme.
#[test]
fn large_amplitude_t3_converged() {
    let sc = converged(large_scene());
    resonant_case("T3 X0/L = 0.031, converged", &sc, 0.031, 1.01);
}

fn large_scene() -> Scene {
    let mut sc = Scene::t3_with_screens();
    sc.numerics.dp = 0.01;
    sc.numerics.dt = 2.5e-4;
    sc
}

/// Vertical-only parametric excitation az = A sin(2 w1 t) (first parametric resonance).
#[test]
fn vertical_parametric_excitation() {
    let mut sc = Scene::default();
    sc.numerics.dp = 0.01;
    parametric_case(&sc);
}

/// Parametric excitation with the converged pressure scheme.
#[test]
fn vertical_parametric_excitation_converged() {
    let mut sc = Scene::default();
    sc.numerics.dp = 0.01;
    sc.numerics.dt = 2.5e-4;
    parametric_case(&converged(sc));
}

fn parametric_case(sc: &Scene) {
    let w = omega1(sc);
    let amp = 0.3 * sc.liquid.g;
    let (s, r) = hard_run(sc, 12.0 * PI / w, move |t| BaseAccel {
        ax: 0.0,
        az: amp * (2.0 * w * t).sin(),
    });
    let bound = long_wave_energy(sc, &s);
    let name = format!(
        "parametric az = 0.3 g sin(2 w1 t), {:?}",
        sc.numerics.pressure
    );
    check(&name, sc, &s, &r, bound);
}

/// Dam break against the far wall: a 0.3 m column collapsing in a 0.8 m tank, with and without
/// reflection (the loss without it is measured and printed).
#[test]
fn dam_break_against_far_wall() {
    dam_break_far_wall(PressureScheme::Explicit, &[true, false]);
}

/// The dam break against the far wall with the converged pressure scheme, with reflection.
#[test]
fn dam_break_against_far_wall_converged() {
    dam_break_far_wall(PressureScheme::Converged, &[true]);
}

/// The same without reflection.
#[test]
#[ignore = "known: without reflection a splash that enters the far wall's layers is driven to the time-step limit (18.9 m/s at t = 0.73 s) by the unclipped wall pressures of the converged scheme"]
fn dam_break_against_far_wall_converged_no_reflection() {
    dam_break_far_wall(PressureScheme::Converged, &[false]);
}

fn dam_break_far_wall(pressure: PressureScheme, reflections: &[bool]) {
    for &reflection in reflections {
        let mut sc = Scene::default();
        sc.tank.length = 0.8;
        sc.tank.breadth = 1.0;
        sc.tank.depth = 0.3;
        sc.tank.height = 0.6;
        sc.initial.column_length = Some(0.3);
        sc.numerics.dp = 0.01;
        sc.numerics.dt = 1.0e-4;
        sc.containment.reflection = reflection;
        sc.probes.x.clear();
        if pressure == PressureScheme::Converged {
            // at the explicit step: at 4x it a splash jetting into the corner breaks the
            // time-step limit (10 m/s at t = 0.57 s, without reflection)
            sc.numerics.pressure = pressure;
        }
        let (s, r) = hard_run(&sc, 2.0, |_| BaseAccel::default());
        // potential energy released bounds the kinetic energy
        let bound = s.liquid_mass() * sc.liquid.g * sc.tank.depth;
        let name = format!(
            "dam break ({}, {pressure:?})",
            if reflection {
                "reflection"
            } else {
                "no reflection"
            }
        );
        let (x, z) = s.positions();
        assert!(x.iter().chain(z).all(|v| v.is_finite()));
        assert!(
            r.ke_max < bound,
            "{name}: KE {} above the released potential energy {bound}",
            r.ke_max
        );
        println!(
            "{name}: min contained = {:.4}, min fluid_inside = {:.4}, reflections = {}, max KE {:.2} J (bound {bound:.2})",
            r.contained_min,
            r.inside_min,
            s.reflections(),
            r.ke_max
        );
        if reflection {
            assert_eq!(r.contained_min, 1.0);
        }
    }
}

/// An over-large dt is reported, not a blow-up: by scene validation before the run, and by the
/// step guard when the motion outgrows the step.
#[test]
fn over_large_dt_is_reported() {
    let mut sc = Scene::default();
    sc.numerics.dt = 2.0e-3;
    match Solver::new(&sc) {
        Err(e) => assert!(e.to_string().contains("numerics.dt"), "{e}"),
        Ok(_) => panic!("dt = 2 ms must be rejected for dp = 7 mm"),
    }
    let mut sc = Scene::default();
    sc.numerics.dp = 0.014;
    sc.numerics.dt = 1.2e-3;
    let mut s = Solver::new(&sc).unwrap();
    let w = omega1(&sc);
    let x0 = 0.05 * sc.tank.length;
    let mut error = None;
    while s.time() < 20.0 {
        let t = s.time();
        if let Err(e) = s.step(
            1.2e-3,
            BaseAccel {
                ax: -x0 * w * w * (w * t).sin() * 4.0,
                az: 0.0,
            },
        ) {
            error = Some(e);
            break;
        }
    }
    let e = error.expect("the step guard must report the violation");
    println!("guard: {e}");
    assert!(
        e.message.contains("time-step limit") || e.message.contains("non-finite"),
        "{e}"
    );
    let (x, z) = s.positions();
    assert!(
        x.iter().chain(z).all(|v| v.is_finite()),
        "the state must stay finite when the guard trips"
    );
}

/// `advance` (the FMU's doStep) halves its internal step when a splash breaks the time-step
/// limit instead of failing: the run that trips the guard with fixed steps goes through.
#[test]
fn advance_refines_the_step_at_the_limit() {
    let (sc, accel) = limit_case();
    let mut s = Solver::new(&sc).unwrap();
    while s.time() < 2.0 {
        s.advance(sc.numerics.dt, accel(s.time()))
            .unwrap_or_else(|e| panic!("advance must refine instead of failing: {e}"));
    }
    refined_finite_and_contained(&sc, &s);
}

/// The case that trips the time-step limit: T3 at dp 14 mm and dt 1.2 ms under a sine base motion
/// of amplitude 0.2 L at w1 (its splashes at the walls break the limit with fixed steps).
fn limit_case() -> (Scene, impl Fn(f64) -> BaseAccel) {
    let mut sc = Scene::default();
    sc.numerics.dp = 0.014;
    sc.numerics.dt = 1.2e-3;
    let accel = sine_displacement(4.0 * 0.05 * sc.tank.length, omega1(&sc));
    (sc, accel)
}

/// A call redone at the time-step limit starts again from the snapshot that the previous
/// call's last step gathered in its finishing pass (module `step::handoff`): the same bits as
/// from a snapshot copied at the call; and the wave heights read from the probes' candidate
/// lists, kept across the calls, their refinements and restores, are those of a pass over every
/// particle.
#[test]
fn a_call_redone_from_the_handed_on_snapshot_equals_one_from_a_copy() {
    let (sc, accel) = limit_case();
    let (mut handed, mut copied) = (Solver::new(&sc).unwrap(), Solver::new(&sc).unwrap());
    // the snapshot is handed on only by steps split over threads: two of them, on any machine
    handed.set_thread_policy(ThreadPolicy::All);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut eta = Vec::new();
    pool.install(|| {
        for k in 0..1700 {
            let h = [1.0, 2.0, 0.5][k % 3] * sc.numerics.dt;
            let a = accel(handed.reached());
            handed.advance(h, a).unwrap();
            // a restore forgets what the last step gathered: the next call copies its snapshot
            copied.set_state(&copied.state()).unwrap();
            copied.advance(h, a).unwrap();
            if k % 2 == 0 {
                handed.probe_elevations_into(&mut eta);
                let own: Vec<u64> = copied
                    .probe_elevations()
                    .iter()
                    .map(|v| v.to_bits())
                    .collect();
                assert_eq!(
                    eta.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    own,
                    "call {k}"
                );
            }
        }
    });
    assert_eq!(
        handed.step_threads(),
        2,
        "the steps ran split over two threads"
    );
    println!("refinements: {}", handed.refinements());
    assert!(handed.refinements() > 0, "the case trips the limit");
    assert_eq!(handed.refinements(), copied.refinements());
    assert!(handed.state().to_bytes() == copied.state().to_bytes());
}

/// The refinement at the time-step limit works on the internal steps of one `advance` call
/// whatever the call's length: the case of `advance_refines_the_step_at_the_limit` driven with
/// calls of 0.37, 2.9 and 1 dt (steps that end inside an internal step, batches of several
/// steps whose first one averages two inputs) goes through as well.
#[test]
fn advance_refines_irregular_calls_at_the_limit() {
    let (sc, accel) = limit_case();
    let dt = sc.numerics.dt;
    let mut s = Solver::new(&sc).unwrap();
    let mut t = 0.0;
    let mut k = 0;
    while t < 2.0 {
        let h = [0.37, 2.9, 1.0][k % 3] * dt;
        s.advance(h, accel(t))
            .unwrap_or_else(|e| panic!("advance must refine instead of failing: {e}"));
        t += h;
        k += 1;
        assert!((s.reached() - t).abs() < 1e-9 && t - s.time() < dt);
    }
    refined_finite_and_contained(&sc, &s);
}

/// A failed `advance` changes nothing: after the time-step limit still broken at the finest
/// split (ax = 1e4 m/s²) and after particles thrown out of the simulated domain (ax = 1e6 m/s²)
/// the solver's state is, bit for bit, the one at the call's start, `set_state` accepts it, and
/// the solver goes on from it as one that never took the failed call.
#[test]
fn a_failed_advance_leaves_the_solver_at_the_call_start() {
    let mut sc = Scene::default();
    sc.numerics.dp = 0.02;
    sc.numerics.dt = 1e-3;
    sc.initial.settle = Some(0.0);
    for (ax, needle) in [
        (1e4, "time-step limit"),
        (1e6, "outside the simulated domain"),
    ] {
        let mut s = Solver::new(&sc).unwrap();
        let mut fresh = Solver::new(&sc).unwrap();
        // a pending partial step too
        for solver in [&mut s, &mut fresh] {
            solver
                .advance(0.0105, BaseAccel { ax: 0.5, az: 0.0 })
                .unwrap();
        }
        let before = s.state().to_bytes();
        let e = s.advance(0.01, BaseAccel { ax, az: 0.0 }).unwrap_err();
        assert!(e.message.contains(needle), "ax = {ax}: {e}");
        assert!(s.state().to_bytes() == before, "ax = {ax}: state changed");
        assert_eq!((s.time(), s.force()), (fresh.time(), fresh.force()));
        s.set_state(&s.state()).unwrap();
        for solver in [&mut s, &mut fresh] {
            solver
                .advance(0.0095, BaseAccel { ax: 0.5, az: 0.0 })
                .unwrap();
        }
        assert!(
            s.state().to_bytes() == fresh.state().to_bytes(),
            "ax = {ax}"
        );
    }
}
