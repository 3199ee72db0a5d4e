//! Threads of the FMU's pools (`TunedLiquidDamper::pool`): the owner thread's pool (the owner
//! included, sized like rayon's global pool), then once a second thread calls in the shared pool;
//! instances never add threads. Alone in its test binary, so no other test's threads are counted.

#![cfg(target_os = "linux")]

use std::time::{Duration, Instant};
use TunedLiquidDamper::testing::RawInstance;
use TunedLiquidDamper::vars::{AX, FX};

/// Threads of this process.
fn threads() -> usize {
    std::fs::read_dir("/proc/self/task")
        .expect("/proc/self/task")
        .count()
}

/// Instantiate, initialise a coarse T3, do two steps, free; returns Fx after them.
fn instance_lifetime() -> f64 {
    let c = RawInstance::initialised(c"threads", &[("dp", 0.02), ("dt", 1e-3)]);
    let (ax, fx) = (AX.0, FX.0);
    for k in 0..2 {
        c.set_real(&[ax], &[0.5]);
        c.do_step(k as f64 * 2e-3, 2e-3);
    }
    let mut out = [0.0];
    c.get_real(&[fx], &mut out);
    out[0]
}

#[test]
fn instances_add_no_threads_to_the_owner_pool_and_the_shared_pool() {
    let n = std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let before = threads();
    let fx = instance_lifetime();
    let owner_pool = threads();
    assert_eq!(
        owner_pool - before,
        n - 1,
        "the owner's pool: {n} threads, the owner included"
    );
    for _ in 0..100 {
        assert_eq!(instance_lifetime().to_bits(), fx.to_bits());
        assert_eq!(threads(), owner_pool, "an instance left threads behind");
    }
    // a second thread switches every thread to the shared pool (n threads, built once)
    let other = std::thread::spawn(instance_lifetime).join().unwrap();
    assert_eq!(other.to_bits(), fx.to_bits(), "the shared pool, other bits");
    let shared = threads();
    assert_eq!(shared - owner_pool, n, "the shared pool: {n} threads");
    for _ in 0..10 {
        let r = std::thread::spawn(instance_lifetime).join().unwrap();
        assert_eq!(r.to_bits(), fx.to_bits());
    }
    for _ in 0..100 {
        assert_eq!(instance_lifetime().to_bits(), fx.to_bits());
    }
    // the spawned test threads have ended (joined); give the kernel a moment to reap them
    let t0 = Instant::now();
    while threads() > shared && t0.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(
        threads(),
        shared,
        "instances or threads left threads behind"
    );
}
