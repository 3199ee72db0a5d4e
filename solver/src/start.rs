//! The equilibrium start (scene `initial.settle`): the run begins from the discrete
//! equilibrium of the liquid at rest, not from the square start lattice.
//!
//! The square lattice is not an equilibrium of the discrete operators: from it the surface row
//! and the near-wall columns relax by up to 2.5 dp in the first seconds at h/dp = 1.4, and at
//! h/dp = 1.2 the lattice is unstable (docs/investigations/v1-max-drift.md). The settling run
//! steps the liquid at rest with its velocities damped (time constant [`SETTLE_DAMPING`]); the
//! solver then starts from the settled positions and pressures with zero velocities, the clock
//! at 0 and the forces of the liquid at rest.
//!
//! The settled arrangement depends only on the liquid at rest — tank, liquid, numerics, walls,
//! containment and the initial condition, not on screens (no force on a liquid at rest), probes
//! or excitation — so it is computed once per process for each such combination and cached
//! (the last [`CACHE_ENTRIES`] of them): further instances of the same scene (an FMU's
//! instantiate or reset, a sweep's points) start at once, with the same bits.

use crate::neighbours::BuildError;
use crate::scene::Scene;
use crate::solver::{BaseAccel, Solver, StepError};
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex};

/// Velocity damping time constant of the settling run, s. Measured on the V1 tank: 0.1 s damps
/// the surface row's slow creep as well and leaves it unfinished (0.6–0.8 dp drift after the
/// settle); 0.5 s lets it finish.
pub const SETTLE_DAMPING: f64 = 0.5;

/// Settled arrangements kept per process.
pub const CACHE_ENTRIES: usize = 8;

/// The liquid after the settling run: what a settled solver starts from.
pub(crate) struct Settled {
    /// Positions and pressures (fluid particles), the intermediate positions of the last
    /// settling step and the candidate-list build positions (so that the lists are the same).
    pub arrays: [Vec<f64>; 7],
}

static CACHE: Mutex<Vec<(u64, Arc<Settled>)>> = Mutex::new(Vec::new());

/// The parts of a scene that shape its liquid at rest, with the settling time, as a key.
fn key(scene: &Scene, duration: f64) -> (u64, Scene) {
    let mut s = Scene {
        tank: scene.tank.clone(),
        liquid: scene.liquid.clone(),
        numerics: scene.numerics.clone(),
        walls: scene.walls.clone(),
        containment: scene.containment.clone(),
        initial: scene.initial.clone(),
        ..Scene::default()
    };
    s.probes.x.clear();
    s.initial.settle = Some(0.0);
    let mut h = std::collections::hash_map::DefaultHasher::new();
    s.to_toml().hash(&mut h);
    duration.to_bits().hash(&mut h);
    (h.finish(), s)
}

/// The settled liquid of `scene` (resolved and validated) after `duration` s, from the cache
/// or by a settling run.
pub(crate) fn settled(scene: &Scene, duration: f64) -> Result<Arc<Settled>, StepError> {
    let (k, bare) = key(scene, duration);
    if let Some(hit) = lookup(k) {
        return Ok(hit);
    }
    let mut s = Solver::new(&bare).map_err(|e| StepError {
        time: 0.0,
        message: e.to_string(),
        time_step_limit: false,
    })?;
    s.settle_run(duration)?;
    let st = Arc::new(s.settled_state());
    let mut cache = CACHE.lock().unwrap_or_else(|p| p.into_inner());
    if !cache.iter().any(|(c, _)| *c == k) {
        if cache.len() >= CACHE_ENTRIES {
            cache.remove(0);
        }
        cache.push((k, st.clone()));
    }
    Ok(st)
}

fn lookup(k: u64) -> Option<Arc<Settled>> {
    let cache = CACHE.lock().unwrap_or_else(|p| p.into_inner());
    cache.iter().find(|(c, _)| *c == k).map(|(_, s)| s.clone())
}

impl Solver {
    /// The settling run: `duration` s at rest with the velocities damped.
    fn settle_run(&mut self, duration: f64) -> Result<(), StepError> {
        let dt = self.cfg.dt_max;
        let keep = (-dt / SETTLE_DAMPING).exp();
        for _ in 0..(duration / dt).round() as u64 {
            self.step(dt, BaseAccel::default())?;
            self.u
                .iter_mut()
                .chain(self.w.iter_mut())
                .for_each(|v| *v *= keep);
        }
        Ok(())
    }

    fn settled_state(&self) -> Settled {
        let (xc, zc) = self.nl_candidate_positions();
        let (xc, zc) = (xc.to_vec(), zc.to_vec());
        Settled {
            arrays: [
                self.x.clone(),
                self.z.clone(),
                self.p.clone(),
                self.xs.clone(),
                self.zs.clone(),
                xc,
                zc,
            ],
        }
    }

    /// Start from a settled liquid: its positions and pressures, at rest, t = 0.
    pub(crate) fn start_from(&mut self, st: &Settled) -> Result<(), BuildError> {
        let [x, z, p, xs, zs, xc, zc] = &st.arrays;
        self.x.copy_from_slice(x);
        self.z.copy_from_slice(z);
        self.p.copy_from_slice(p);
        self.xs.copy_from_slice(xs);
        self.zs.copy_from_slice(zs);
        self.u.fill(0.0);
        self.w.fill(0.0);
        self.rebuild_neighbours(xc, zc)
    }
}
