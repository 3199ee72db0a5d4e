//! Thread blocks of the per-step parallel loops (DESIGN §6).
//!
//! Every per-particle loop of a step is split into the same contiguous blocks of particle
//! indices, one per thread (rounded up to a power of two), instead of rayon's default adaptive
//! splitting. The step runs on one pool thread, which keeps the first block; the other block is
//! stolen by the second thread. With a fixed split the same thread handles the same particles in
//! every loop of the step, so the neighbour lists a thread writes are the lists it reads next,
//! in its own cache: measured on the 2-core machine, adaptive splitting made the second thread's
//! share of the passes ~40 % slower than the same work on one thread (the lists migrated between
//! cores every loop). Results do not depend on the split: every item is computed independently.

/// Minimum items per rayon task (`with_min_len`) so that a loop over `n` items splits into
/// exactly one contiguous block per thread (the thread count rounded up to a power of two).
pub(crate) fn min_len(n: usize) -> usize {
    let blocks = rayon::current_num_threads().next_power_of_two();
    (n / blocks).max(1)
}
