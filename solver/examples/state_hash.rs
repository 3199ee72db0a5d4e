//! Bit-identity check of the solver: a short resonant run of the T3 tank with its two screens,
//! then a hash of everything the run leaves (particle state, wall pressures, forces, screen
//! forces, probes, the serialised solver state).
//!
//! ```text
//! cargo run --release -p tld-solver --example state_hash -- [THREADS] [SECONDS] [VARIANT] [X0/L] [DP]
//! ```
//!
//! VARIANT `screens` (default) is the T3 tank with its screens and the scene's default
//! effects; `bare` has no screens, no viscosity, the buffer zone on and no reflection;
//! `violent` has the screens, a lid and ten times the base motion (reflections); `accurate` is
//! the screens' scene with the preset `accurate` (the converged pressure scheme). X0/L
//! overrides the variant's base motion amplitude, DP the particle spacing (m; dt = dp / 10 s/m).
//!
//! Two builds that print the same hashes for the same arguments step the same bits; a change
//! meant to keep the numbers (a restructuring, a faster loop) must leave them unchanged, at one
//! thread and at several. Defaults: 1 thread, 3 simulated seconds, dp = 10 mm, dt = 1 ms,
//! horizontal base motion X0 = 0.005 L at the first sloshing frequency plus a small vertical
//! acceleration at twice it.

use tld_solver::{BaseAccel, Scene, Solver};

/// FNV-1a over 64-bit words.
struct Hash(u64);

impl Hash {
    fn new() -> Hash {
        Hash(0xcbf2_9ce4_8422_2325)
    }

    fn bytes(&mut self, b: &[u8]) {
        for &byte in b {
            self.0 ^= byte as u64;
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }

    fn values(&mut self, v: &[f64]) {
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let threads: usize = args.next().map_or(1, |a| a.parse().expect("THREADS"));
    let seconds: f64 = args.next().map_or(3.0, |a| a.parse().expect("SECONDS"));
    let variant = args.next().unwrap_or_else(|| "screens".into());
    let mut scene = Scene::t3_with_screens();
    scene.numerics.dp = 0.01;
    scene.numerics.dt = 1.0e-3;
    let mut amplitude = 0.005;
    match variant.as_str() {
        "screens" => {}
        "bare" => {
            scene.screens.clear();
            scene.liquid.nu = 0.0;
            scene.containment.buffer_zone = true;
            scene.containment.reflection = false;
            amplitude = 0.01;
        }
        "violent" => {
            scene.tank.ceiling = true;
            amplitude = 0.05;
        }
        "accurate" => scene.numerics.preset = Some("accurate".into()),
        v => panic!("unknown variant {v} (screens, bare, violent, accurate)"),
    }
    if let Some(a) = args.next() {
        amplitude = a.parse().expect("X0/L");
    }
    if let Some(dp) = args.next() {
        scene.numerics.dp = dp.parse().expect("DP");
        scene.numerics.dt = scene.numerics.dp / 10.0;
    }
    let (l, h, g) = (scene.tank.length, scene.tank.depth, scene.liquid.g);
    let w1 = tld_cosim::mech::natural_frequency(1, l, h, g);
    let x0 = amplitude * l;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let mut s = Solver::new(&scene).expect("scene");
        let dt = scene.numerics.dt;
        let n = (seconds / dt).round() as u64;
        let mut eta = Vec::new();
        for k in 0..n {
            let t = k as f64 * dt;
            let a = BaseAccel {
                ax: -x0 * w1 * w1 * (w1 * t).sin(),
                az: 0.2 * (2.0 * w1 * t).sin(),
            };
            s.advance(dt, a).expect("step");
            // the wave heights read after every step, as an FMU host reading eta does
            s.probe_elevations_into(&mut eta);
        }
        assert_eq!(
            eta.iter().map(|e| e.to_bits()).collect::<Vec<_>>(),
            s.probe_elevations()
                .iter()
                .map(|e| e.to_bits())
                .collect::<Vec<_>>(),
            "the read from the probes' candidate lists differs from a pass over every particle"
        );
        let mut particles = Hash::new();
        let (x, z) = s.positions();
        let (u, w) = s.velocities();
        for a in [x, z, u, w, s.pressures()] {
            particles.values(a);
        }
        let mut outputs = Hash::new();
        outputs.values(s.walls().2);
        let (fm, fw) = (s.force_momentum(), s.force_walls());
        outputs.values(&[fm.fx, fm.fz, fw.fx, fw.fz]);
        outputs.values(&s.screen_forces());
        outputs.values(&eta);
        let mut state = Hash::new();
        state.bytes(&s.state().to_bytes());
        println!(
            "{variant} threads {threads} t {:.3} s steps {} refinements {} particles {:016x} outputs {:016x} state {:016x} \
             reflections {} Fx {:.6e}",
            s.time(),
            s.steps(),
            s.refinements(),
            particles.0,
            outputs.0,
            state.0,
            s.reflections(),
            s.force().fx
        );
    });
}
