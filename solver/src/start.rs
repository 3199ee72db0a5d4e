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

use crate::fluid::FluidState;
use crate::scene::Scene;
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
    /// The fluid particles: positions, pressures and the predicted positions of the last
    /// settling step (velocities are not kept: a settled start is at rest).
    pub fluid: FluidState,
    /// Positions at which the candidate lists were built, x (m): with them the lists of the
    /// start are those of the settling run's end.
    pub candidate_x: Vec<f64>,
    /// As [`Settled::candidate_x`], z (m).
    pub candidate_z: Vec<f64>,
}

static CACHE: Mutex<Vec<(u64, Arc<Settled>)>> = Mutex::new(Vec::new());

/// The parts of a scene that shape its liquid at rest, with the settling time, as a key, and
/// the scene of the settling run (those parts only, no probes, no settle of its own, stepping
/// at [`Scene::settle_dt`]).
pub(crate) fn key(scene: &Scene, duration: f64) -> (u64, Scene) {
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
    s.numerics.dt = scene.settle_dt();
    s.initial.settle = Some(0.0);
    let mut h = std::collections::hash_map::DefaultHasher::new();
    s.to_toml().hash(&mut h);
    duration.to_bits().hash(&mut h);
    (h.finish(), s)
}

/// The cached settled liquid of key `k`, if any.
pub(crate) fn lookup(k: u64) -> Option<Arc<Settled>> {
    let cache = CACHE.lock().unwrap_or_else(|p| p.into_inner());
    cache.iter().find(|(c, _)| *c == k).map(|(_, s)| s.clone())
}

/// Keep the settled liquid of key `k` (the oldest of [`CACHE_ENTRIES`] makes room).
pub(crate) fn remember(k: u64, st: Settled) -> Arc<Settled> {
    let st = Arc::new(st);
    let mut cache = CACHE.lock().unwrap_or_else(|p| p.into_inner());
    if !cache.iter().any(|(c, _)| *c == k) {
        if cache.len() >= CACHE_ENTRIES {
            cache.remove(0);
        }
        cache.push((k, st.clone()));
    }
    st
}
