//! `tld bench`: wall time per simulated second and particle-steps per second (DESIGN §6),
//! on T3 defaults under resonant sine base motion X0/L = 0.005. Timing lives here, never in tests.

use std::time::Instant;
use tld_solver::{BaseAccel, Scene, Solver};

/// Result of one benchmark case.
pub struct BenchResult {
    /// Wall seconds per simulated second.
    pub wall_per_sim: f64,
    /// Fluid particle-steps per wall second.
    pub particle_steps_per_s: f64,
}

/// Time `duration` simulated seconds of `scene` at resonance (X0/L = `x0_l`) after a 0.2 s warm-up.
pub fn measure(scene: &Scene, duration: f64, x0_l: f64) -> Result<BenchResult, String> {
    measure_with(scene, duration, x0_l, 0.0, false)
}

/// As [`measure`], with a vertical acceleration `az_amp` sin(2 w1 t) (m/s2) and, if
/// `read_probes`, the wave heights read after every step (an FMU host reading eta each step).
pub fn measure_with(
    scene: &Scene,
    duration: f64,
    x0_l: f64,
    az_amp: f64,
    read_probes: bool,
) -> Result<BenchResult, String> {
    let mut s = Solver::new(scene).map_err(|e| e.to_string())?;
    let w1 = crate::sweep::omega1(scene);
    let x0 = x0_l * scene.tank.length;
    let accel = |time: f64| BaseAccel {
        ax: -x0 * w1 * w1 * (w1 * time).sin(),
        az: az_amp * (2.0 * w1 * time).sin(),
    };
    let dt = s.dt();
    while s.time() < 0.2 {
        let a = accel(s.time());
        s.step(dt, a).map_err(|e| e.to_string())?;
    }
    let (t0, n0) = (Instant::now(), s.steps());
    let tsim0 = s.time();
    let mut sink = 0.0;
    while s.time() < tsim0 + duration {
        let a = accel(s.time());
        s.step(dt, a).map_err(|e| e.to_string())?;
        if read_probes {
            sink += s.probe_elevations().iter().sum::<f64>();
        }
    }
    std::hint::black_box(sink);
    let wall = t0.elapsed().as_secs_f64();
    let steps = (s.steps() - n0) as f64;
    Ok(BenchResult {
        wall_per_sim: wall / (s.time() - tsim0),
        particle_steps_per_s: steps * s.n_fluid() as f64 / wall,
    })
}

/// As [`measure`], through the packaged FMU (`target/fmu/TunedLiquidDamper.fmu`, rebuilt when
/// stale) at its defaults (T3 with screens, dt = 5e-4 s): one fmi2DoStep per SPH step with `ax`
/// set before it and every output (`Fx`, `Fz`, the three `eta`) read after it, as the
/// co-simulation master does. The FMU runs on
/// its own rayon pool, sized by `RAYON_NUM_THREADS` (default: all cores). Returns the result
/// and the fluid particle count.
pub fn measure_fmu(duration: f64, x0_l: f64) -> Result<(BenchResult, usize), String> {
    use tld_cosim::TldModel;
    let fmu = crate::fmu_host::ensure_fmu(true)?;
    let mut tld = crate::fmu_host::FmuTld::load(&fmu, "bench", &[], false)?;
    tld.checkpoint_every = 0;
    let t = Scene::t3_with_screens();
    let n_fluid = Solver::new(&t).map_err(|e| e.to_string())?.n_fluid();
    let w1 = crate::sweep::omega1(&t);
    let x0 = x0_l * t.tank.length;
    let dt = t.numerics.dt;
    let accel = |time: f64| -x0 * w1 * w1 * (w1 * time).sin();
    let warm = (0.2 / dt).round() as usize;
    let n = (duration / dt).round() as usize;
    let mut sink = 0.0;
    for k in 0..warm {
        sink += tld.step(dt, accel(k as f64 * dt), 0.0)?.fx;
    }
    let t0 = Instant::now();
    for k in warm..warm + n {
        sink += tld.step(dt, accel(k as f64 * dt), 0.0)?.fx;
    }
    let wall = t0.elapsed().as_secs_f64();
    std::hint::black_box(sink);
    Ok((
        BenchResult {
            wall_per_sim: wall / (n as f64 * dt),
            particle_steps_per_s: (n * n_fluid) as f64 / wall,
        },
        n_fluid,
    ))
}

/// Run `f` inside a rayon pool of `threads` threads.
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

/// The cost of each effect (DESIGN §4): wall-s per simulated s of T3 with the effect on and off,
/// 2 threads. An absent effect must cost nothing; a present-but-zero screen (Cl = 0) is shown too.
pub fn effects(duration: f64) -> Result<Vec<(String, f64)>, String> {
    let base = Scene::default();
    let with_screens = Scene::t3_with_screens();
    let mut zero_screens = with_screens.clone();
    zero_screens.screens.iter_mut().for_each(|s| s.cl = 0.0);
    let mut lid = base.clone();
    lid.tank.ceiling = true;
    lid.tank.height = 1.2 * lid.tank.depth;
    let mut inviscid = base.clone();
    inviscid.liquid.nu = 0.0;
    let mut no_reflection = base.clone();
    no_reflection.containment.reflection = false;
    let mut full_support = base.clone();
    full_support.containment.wall_velocity_q = 2.0;
    let mut buffer = base.clone();
    buffer.containment.buffer_zone = true;
    let mut no_probes = base.clone();
    no_probes.probes.x.clear();
    let cases: Vec<(&str, Scene, f64, bool)> = vec![
        (
            "clean tank (no screens, open top, nu = 1e-6, reflection, q_b = 1, probes not read)",
            base.clone(),
            0.0,
            false,
        ),
        ("+ 2 screens (Cl = 2.16)", with_screens, 0.0, false),
        (
            "+ 2 screens with Cl = 0 (present, zero)",
            zero_screens,
            0.0,
            false,
        ),
        ("+ lid (G/h = 0.2)", lid, 0.0, false),
        (
            "+ vertical excitation az = 0.1 g sin(2 w1 t)",
            base.clone(),
            0.981,
            false,
        ),
        ("nu = 0 (viscous sum off)", inviscid, 0.0, false),
        ("+ 3 probes read every step", base.clone(), 0.0, true),
        ("no probes at all", no_probes, 0.0, false),
        ("reflection off", no_reflection, 0.0, false),
        ("wall-velocity support q_b = 2", full_support, 0.0, false),
        ("+ buffer zone", buffer, 0.0, false),
    ];
    let mut out = Vec::new();
    for (name, scene, az, probes) in cases {
        let r = with_threads(2, || measure_with(&scene, duration, 0.005, az, probes))?;
        println!("{:<80} {:>8.3}", name, r.wall_per_sim);
        out.push((name.to_string(), r.wall_per_sim));
    }
    Ok(out)
}
