//! Thread blocks of the per-step parallel loops (docs/model.md#neighbour-lists-and-arithmetic).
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

/// Copy nine per-particle arrays of one length into `dst` (resized to it), all in one parallel
/// loop by thread blocks: each thread copies the particles it works on (no allocation once the
/// destinations hold the length).
pub(crate) fn copy_nine(dst: [&mut Vec<f64>; 9], src: [&[f64]; 9]) {
    use rayon::prelude::*;
    let len = min_len(src[0].len());
    let [d0, d1, d2, d3, d4, d5, d6, d7, d8] = dst;
    for (d, s) in [
        &mut *d0, &mut *d1, &mut *d2, &mut *d3, &mut *d4, &mut *d5, &mut *d6, &mut *d7, &mut *d8,
    ]
    .into_iter()
    .zip(src)
    {
        d.resize(s.len(), 0.0);
    }
    (
        d0.par_chunks_mut(len),
        d1.par_chunks_mut(len),
        d2.par_chunks_mut(len),
        d3.par_chunks_mut(len),
        d4.par_chunks_mut(len),
        d5.par_chunks_mut(len),
        d6.par_chunks_mut(len),
        d7.par_chunks_mut(len),
        d8.par_chunks_mut(len),
    )
        .into_par_iter()
        .enumerate()
        .for_each(|(b, (c0, c1, c2, c3, c4, c5, c6, c7, c8))| {
            let i0 = b * len;
            for (c, s) in [c0, c1, c2, c3, c4, c5, c6, c7, c8].into_iter().zip(src) {
                c.copy_from_slice(&s[i0..i0 + c.len()]);
            }
        });
}
