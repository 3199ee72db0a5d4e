//! Memory of a solver per particle, counted by this test binary's allocator: the peak of the
//! bytes allocated while a solver is built and stepped, over its particle count, stays within
//! the figures the resource bounds quote (`BYTES_PER_FLUID`, `BYTES_PER_WALL` in
//! `solver/src/solver.rs`; docs/fmu.md "Resource bounds"). Alone in its binary, so no other
//! test allocates meanwhile.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use tld_solver::{BaseAccel, Scene, Solver};

/// The system allocator, counting the bytes in use and their peak.
struct Counting;

static IN_USE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = IN_USE.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        IN_USE.fetch_sub(l.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn memory_per_particle() {
    // a long shallow tank at a fine dp: 80 000 fluid particles, with screens and probes
    let mut sc = Scene::t3_with_screens();
    sc.tank.length = 5.0;
    sc.tank.depth = 0.1;
    sc.tank.height = 0.3;
    sc.numerics.dp = 0.0025;
    sc.numerics.dt = 2e-4;
    // the solver's own memory, started from the lattice: the default equilibrium start would
    // first run a settling solver (3 s at this dp is above the settling-work bound)
    sc.initial.settle = Some(0.0);
    // the thread pool first, so its threads are not counted
    rayon::ThreadPoolBuilder::new().build_global().ok();
    let base = IN_USE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let mut s = Solver::new(&sc).unwrap();
    for k in 0..6 {
        let ax = if k % 2 == 0 { 2.0 } else { -2.0 };
        s.advance(0.002, BaseAccel { ax, az: 0.0 }).unwrap();
    }
    let _ = s.probe_elevations();
    let st = s.state();
    let peak = PEAK.load(Ordering::Relaxed) - base;
    let (nf, nw) = (s.n_fluid() as f64, s.n_wall() as f64);
    let quoted = nf * tld_solver::BYTES_PER_FLUID as f64 + nw * tld_solver::BYTES_PER_WALL as f64;
    println!(
        "{nf} fluid, {nw} wall particles: peak {:.1} MB = {:.0} bytes per fluid particle \
         (walls included); the bounds quote {:.1} MB",
        peak as f64 / 1e6,
        peak as f64 / nf,
        quoted / 1e6
    );
    assert!(st.n_fluid() == s.n_fluid());
    assert!(peak as f64 <= quoted, "peak {peak} bytes > quoted {quoted}");
    assert!(
        peak as f64 >= 0.5 * quoted,
        "the quoted figure is far above the peak {peak}"
    );
}
