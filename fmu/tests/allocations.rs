//! Allocations of a co-simulation step through the FMI calls, counted by this test binary's
//! allocator: once an instance has stepped a little (its neighbour lists, scratch and probe
//! columns at their working size), a master's step — `fmi2SetReal` of ax, `fmi2DoStep` of one
//! internal step, `fmi2GetReal` of Fx, Fz and the three wave heights — makes no allocator call
//! (docs/fmu.md, "Cost of the FMI layer"): a real-time host's step has no allocation to wait
//! for. Alone in its binary, so no other test allocates meanwhile.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use TunedLiquidDamper::testing::{vrs, RawInstance};

/// The system allocator, counting its allocation calls (reallocations included).
struct Counting;

static CALLS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        CALLS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new_size: usize) -> *mut u8 {
        CALLS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(p, l, new_size) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn a_master_step_allocates_nothing_once_warm() {
    // T3 with screens at dp 14 mm, dt 1 ms, swayed at resonance (f1 = 0.6 Hz) with
    // X0/L = 0.005, so the liquid moves and the neighbour lists are rebuilt in the count
    let (dt, f1, x0) = (1e-3, 0.6, 0.005 * 0.966);
    // the pool's threads always: the automatic choice would log (a formatted line) when a
    // loaded machine makes it drop a thread, which is the one exception
    std::env::set_var("TLD_STEP_THREADS", "all");
    let fmu = RawInstance::initialised(c"alloc", &[("dp", 0.014), ("dt", dt)]);
    let ax = vrs(&["ax"]);
    let out = vrs(&["Fx", "Fz", "eta_left", "eta_center", "eta_right"]);
    let mut values = [0.0; 5];
    let w = 2.0 * std::f64::consts::PI * f1;
    let mut step = |k: usize| {
        let t = k as f64 * dt;
        fmu.set_real(&ax, &[x0 * w * w * (w * t).sin()]);
        fmu.do_step(t, dt);
        fmu.get_real(&out, &mut values);
        values.iter().sum::<f64>()
    };
    // 4 s to reach the working size, then 2 s counted
    for k in 0..4000 {
        step(k);
    }
    let before = CALLS.load(Ordering::Relaxed);
    let mut sink = 0.0;
    for k in 4000..6000 {
        sink += step(k);
    }
    let calls = CALLS.load(Ordering::Relaxed) - before;
    assert!(sink.is_finite());
    assert_eq!(calls, 0, "{calls} allocator calls over 2 000 master steps");
}
