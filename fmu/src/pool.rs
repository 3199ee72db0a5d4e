//! Where the solver's parallel loops run (docs/fmu.md, "Threads").
//!
//! A host calls fmi2DoStep from its own thread. The first host thread that calls into a solver
//! (fmi2ExitInitializationMode, normally) becomes the library's *owner thread*: it gets a rayon
//! pool in which **it is worker 0** (`ThreadPoolBuilder::use_current_thread`) and the other
//! workers are spawned, as many threads in total as `RAYON_NUM_THREADS` says at that moment, else
//! one per core. Its doSteps run on the host's thread itself, which keeps the first thread block
//! of every parallel loop (`tld_solver`'s blocks) while the workers steal the others: nothing is
//! handed to a pool thread and back, and the host thread never sleeps on a latch meanwhile.
//!
//! * Every instance the owner thread steps shares that pool, so instantiating and freeing
//!   instances creates no threads.
//! * As soon as a second host thread calls in, every thread, the owner included, switches for
//!   good to one *shared* pool (built then, sized the same way): the call is handed to a pool
//!   thread and the caller waits. Instances stepped concurrently from several threads thus share
//!   `RAYON_NUM_THREADS` (or one per core) threads; one pool per host thread would put twice as
//!   many busy threads as cores on the machine (measured: two concurrent co-simulations 1.65
//!   times slower). The owner's pool then idles.
//! * The owner's pool is thread-local: when the owner thread ends, its workers exit. What stays is
//!   rayon's small bookkeeping of that thread (a `use_current_thread` worker keeps its pool's
//!   registry alive), and a later thread uses the shared pool.
//! * If the owner's pool cannot be built (the owner already works for another pool of this
//!   library's rayon, e.g. a Rust test calling in from inside a pool; threads cannot be spawned)
//!   or the thread is being torn down, the call goes to the shared pool too; if that cannot be
//!   built either, to rayon's global pool (`rayon::scope`).
//!
//! Results do not depend on which pool runs a step, only on its thread count (solver test
//! `results_do_not_depend_on_the_thread_count`).

use rayon::{ThreadPool, ThreadPoolBuilder};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};

/// [`OWNER`] before any thread called in.
const NOBODY: u64 = 0;
/// [`OWNER`] once a second thread called in: every thread uses the shared pool.
const SHARED: u64 = u64::MAX;

/// Id of the owner thread ([`THREAD_ID`]), or [`NOBODY`], or [`SHARED`].
static OWNER: AtomicU64 = AtomicU64::new(NOBODY);
/// Source of [`THREAD_ID`]s.
static NEXT_ID: AtomicU64 = AtomicU64::new(1);

thread_local! {
    /// A process-unique id of this thread (never reused, never [`NOBODY`] or [`SHARED`]).
    static THREAD_ID: u64 = NEXT_ID.fetch_add(1, Ordering::Relaxed);
    /// The owner thread's pool (built on its first call), `None` if it could not be built.
    static POOL: Option<Arc<ThreadPool>> = ThreadPoolBuilder::new()
        .thread_name(|i| format!("tld-fmu-{i}"))
        .use_current_thread()
        .build()
        .ok()
        .map(|pool| {
            // a worker registers with the deques' epoch collector at its first steal, an
            // allocation; the host thread may steal for the first time only many doSteps in
            // (when the other worker is late to a job), so it registers here instead
            let _ = crossbeam_epoch::is_pinned();
            Arc::new(pool)
        });
}

/// Whether the calling thread is (or now becomes) the owner thread; `false` once a second
/// thread has called in (which switches every thread to the shared pool).
fn owns() -> bool {
    let Ok(me) = THREAD_ID.try_with(|id| *id) else {
        return false;
    };
    match OWNER.compare_exchange(NOBODY, me, Ordering::AcqRel, Ordering::Acquire) {
        Ok(_) => true,
        Err(owner) if owner == me => true,
        Err(SHARED) => false,
        Err(_) => {
            OWNER.store(SHARED, Ordering::Release);
            false
        }
    }
}

/// The pool every thread uses once a second thread has called in, built then.
fn shared() -> Option<&'static ThreadPool> {
    static SHARED_POOL: OnceLock<Option<ThreadPool>> = OnceLock::new();
    SHARED_POOL
        .get_or_init(|| {
            ThreadPoolBuilder::new()
                .thread_name(|i| format!("tld-fmu-shared-{i}"))
                .build()
                .ok()
        })
        .as_ref()
}

/// Run `f` where the calling thread's parallel loops belong (see the module docs): inline on the
/// owner thread inside its pool, else handed to the shared pool (rayon's global pool if that
/// cannot be built). A panic in `f` unwinds to the caller.
pub fn run<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    let own = if owns() {
        POOL.try_with(Option::clone).ok().flatten()
    } else {
        None
    };
    if let Some(pool) = own {
        return pool.install(f);
    }
    match shared() {
        Some(pool) => pool.install(f),
        None => rayon::scope(|_| f()),
    }
}
