//! Passes over the half fluid–fluid pair list: each candidate pair (i < j) visited once, its
//! terms added to both particles' sums, in an order that does not depend on the thread count.
//!
//! The particles are cut into the fixed chunks of [`CHUNK`] particles of the step's other
//! chunked loops. A chunk visits the pairs whose first particle it holds, in pair order, and
//! adds both terms of a pair into its own *window*: one slot per particle of the chunk and of
//! the particles after it up to the farthest partner of any pair (at most the next chunk),
//! which no other chunk writes. A partner beyond the window (rare: the lattice orders particles
//! column by column, so partners are a few columns, tens of indices, apart) gets its term in a
//! *far* slot of the chunk instead, numbered in pair order.
//! A particle's sum is then its slot of its own chunk's window, plus its slot of the previous
//! chunk's window, plus its far slots in slot order: a fixed order, so the same bits for any
//! split of the chunks between threads.
//!
//! Pairs beyond the support carry exact zeros (W, the gradient and the Laplacian factor), so
//! visiting every candidate pair, branch-free, gives the sums over the neighbours.

use super::{at, fused, Cand, Fused, List, Neighbours, PairKernel, PairVal, Pairs, SharedMut};
use crate::blocks::{self, CHUNK};
use crate::kernel::Wendland;
use crate::memory::{self, OutOfMemory};
use rayon::prelude::*;

/// Most slots of a chunk's window: its own particles and those of the next chunk.
const WINDOW: usize = 2 * CHUNK;

/// Most sums a pass accumulates per particle.
const MAX_SUMS: usize = 4;

/// The terms one pass adds per fluid–fluid pair, `K` sums per particle.
pub(crate) trait PairTerm<const K: usize>: Sync + Copy {
    /// What the pass reads of the first particle of a pair, loaded once for all its pairs.
    type Own: Copy;
    /// [`PairTerm::Own`] of particle i.
    fn own(&self, i: usize) -> Self::Own;
    /// The terms of the pair (i, j) for i's sums and for j's sums, from the pair's W,
    /// (1/r) dW/dr and Laplacian factor (exact zeros beyond the support).
    fn pair(&self, i: &Self::Own, j: usize, w: f64, f: f64, c: f64) -> ([f64; K], [f64; K]);
    /// Whether the pass takes its pairs four at a time ([`PairTerm::pair4`]).
    const GROUPED: bool = false;
    /// The terms of the four pairs (i, j[q]) with the records `rec[q]` = [W, (1/r) dW/dr,
    /// Laplacian factor, inside] in order: each the bits of [`PairTerm::pair`] (the same
    /// operations, lane by lane). `AVX`: the caller is compiled for AVX (the CPU has it).
    #[inline(always)]
    fn pair4<const AVX: bool>(
        &self,
        i: &Self::Own,
        j: [usize; 4],
        rec: &[[f32; 4]; 4],
    ) -> [([f64; K], [f64; K]); 4] {
        one_at_a_time(self, i, j, rec)
    }
}

/// [`PairTerm::pair`] of the four pairs of [`PairTerm::pair4`], one after the other.
#[inline(always)]
pub(crate) fn one_at_a_time<const K: usize, T: PairTerm<K>>(
    term: &T,
    i: &T::Own,
    j: [usize; 4],
    rec: &[[f32; 4]; 4],
) -> [([f64; K], [f64; K]); 4] {
    std::array::from_fn(|q| {
        let [w, f, c, _] = rec[q];
        term.pair(i, j[q], w as f64, f as f64, c as f64)
    })
}

/// The half-pair layout of the fluid–fluid pairs (from the candidate rebuild) and the sums of
/// the last pass over them.
#[derive(Default)]
pub(crate) struct Half {
    /// Pairs of particle i: `off[i]..off[i + 1]` (pairs are in order of their first particle).
    off: Vec<u32>,
    /// Far slots of chunk k: `far_off[k]..far_off[k + 1]`.
    far_off: Vec<u32>,
    /// Far slots of particle j: `far_in[far_in_off[j]..far_in_off[j + 1]]`, in slot order.
    far_in_off: Vec<u32>,
    far_in: Vec<u32>,
    /// Slots of a chunk's window: its own [`CHUNK`] particles and the next particles up to
    /// the farthest partner of any pair, at most [`WINDOW`].
    span: usize,
    /// [`CHUNK`] slots of zeros (before the first chunk's window), then the chunks' windows,
    /// `span` slots of `K` sums each; and the far slots.
    window: Vec<f64>,
    far: Vec<f64>,
}

impl Half {
    /// The layout of `pairs` (i < j, in order of i) of `n` fluid particles, with the memory of
    /// every later pass (after a candidate rebuild).
    pub(super) fn layout(&mut self, pairs: &Pairs, n: usize) -> Result<(), OutOfMemory> {
        let what = "the neighbour pairs";
        let nchunks = n.div_ceil(CHUNK);
        self.off.clear();
        memory::reserve(&mut self.off, n + 1, what)?;
        self.far_off.clear();
        memory::reserve(&mut self.far_off, nchunks + 1, what)?;
        memory::resize(&mut self.far_in_off, n + 1, 0, what)?;
        self.far_in_off.fill(0);
        // the window reaches the farthest partner, within WINDOW
        let reach = (pairs.a.iter().zip(&pairs.b))
            .map(|(&i, &j)| j as usize - (i as usize - i as usize % CHUNK) + 1)
            .max()
            .unwrap_or(0);
        self.span = reach.clamp(CHUNK, WINDOW);
        let far = |i: usize, j: usize| j - (i - i % CHUNK) >= self.span;
        let mut p = 0;
        let mut nfar = 0u32;
        for i in 0..n {
            if i % CHUNK == 0 {
                self.far_off.push(nfar);
            }
            self.off.push(p as u32);
            while p < pairs.a.len() && pairs.a[p] as usize == i {
                let j = pairs.b[p] as usize;
                if far(i, j) {
                    nfar += 1;
                    self.far_in_off[j + 1] += 1;
                }
                p += 1;
            }
        }
        self.off.push(p as u32);
        self.far_off.push(nfar);
        for j in 0..n {
            self.far_in_off[j + 1] += self.far_in_off[j];
        }
        // far slots in slot order (pair order) per partner: a stable counting sort
        memory::resize(&mut self.far_in, nfar as usize, 0, what)?;
        let mut next = nfar;
        for i in (0..n).rev() {
            for p in (self.off[i]..self.off[i + 1]).rev() {
                let j = pairs.b[p as usize] as usize;
                if far(i, j) {
                    next -= 1;
                    self.far_in_off[j + 1] -= 1;
                    self.far_in[self.far_in_off[j + 1] as usize] = next;
                }
            }
        }
        // the loop above moved each particle's end back to its start: shift the starts down
        for j in 0..n {
            self.far_in_off[j] = self.far_in_off[j + 1];
        }
        self.far_in_off[n] = nfar;
        let slots = CHUNK + nchunks * self.span;
        memory::resize(&mut self.window, slots * MAX_SUMS, 0.0, what)?;
        memory::resize(&mut self.far, nfar as usize * MAX_SUMS, 0.0, what)
    }

    /// Whether the layout is consistent with `pairs` (checked at the rebuild: the passes index
    /// with it unchecked): every pair of particle i has i as its first particle and a partner
    /// at or after i's chunk, and a chunk without far slots has every partner in its window.
    pub(super) fn consistent(&self, pairs: &Pairs) -> bool {
        let npairs = pairs.val.len();
        let nchunks = self.off.len().saturating_sub(1).div_ceil(CHUNK);
        let pairs_of = |i: usize| self.off[i] as usize..self.off[i + 1] as usize;
        let in_window = |i: usize, p: usize| {
            let (a, j, base) = (pairs.a[p] as usize, pairs.b[p] as usize, i - i % CHUNK);
            let k = i / CHUNK;
            a == i && j >= base && (j - base < self.span || self.far_off[k] < self.far_off[k + 1])
        };
        (CHUNK..=WINDOW).contains(&self.span)
            && self.off.windows(2).all(|w| w[0] <= w[1])
            && self.off.last().is_some_and(|&e| e as usize == npairs)
            && pairs.a.len() == npairs
            && pairs.b.len() == npairs
            && self.far_off.len() == nchunks + 1
            && self.far_off.windows(2).all(|w| w[0] <= w[1])
            && (0..self.off.len() - 1).all(|i| pairs_of(i).all(|p| in_window(i, p)))
            && self
                .far_in
                .iter()
                .all(|&s| (s as usize) < self.far.len() / MAX_SUMS)
            && self.far_in_off.windows(2).all(|w| w[0] <= w[1])
            && self
                .far_in_off
                .last()
                .is_some_and(|&e| e as usize == self.far_in.len())
    }

    /// The far sums and windows of `K` sums, as slots.
    fn slots<const K: usize>(&self) -> (&[[f64; K]], &[[f64; K]]) {
        const { assert!(K <= MAX_SUMS) };
        let cast = |v: &[f64]| {
            // SAFETY: [f64; K] has the alignment of f64 and K times its size; the length is
            // rounded down to whole slots.
            unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<[f64; K]>(), v.len() / K) }
        };
        (cast(&self.window), cast(&self.far))
    }
}

/// The per-particle sums of the last pass over the half pair list ([`Neighbours::scatter_ff`]).
#[derive(Clone, Copy)]
pub(crate) struct HalfSums<'a, const K: usize> {
    span: usize,
    window: &'a [[f64; K]],
    far: &'a [[f64; K]],
    far_in_off: &'a [u32],
    far_in: &'a [u32],
}

impl<const K: usize> HalfSums<'_, K> {
    /// The sums of particle i: its slot of its chunk's window, of the previous chunk's window
    /// (zeros before the first chunk), then its far slots in slot order.
    #[inline(always)]
    pub fn of(&self, i: usize) -> [f64; K] {
        let (k, r) = (i / CHUNK, i % CHUNK);
        let own = CHUNK + k * self.span + r;
        let mut s = self.window[own];
        if CHUNK + r < self.span {
            // chunk k - 1's slot of i (the zeros before the first window for k = 0)
            add(&mut s, &self.window[own + CHUNK - self.span]);
        }
        if !self.far.is_empty() {
            let (a, e) = (self.far_in_off[i] as usize, self.far_in_off[i + 1] as usize);
            for &t in &self.far_in[a..e] {
                add(&mut s, &self.far[t as usize]);
            }
        }
        s
    }
}

#[inline(always)]
fn add<const K: usize>(s: &mut [f64; K], t: &[f64; K]) {
    for (s, t) in s.iter_mut().zip(t) {
        *s += t;
    }
}

impl Neighbours {
    /// One pass of `term` over the fluid–fluid pairs of the last build, each pair once, both
    /// particles' sums updated (read them with [`Neighbours::ff_sums`]); one parallel loop over
    /// the chunks, split into the step's thread blocks.
    pub fn scatter_ff<const K: usize, T: PairTerm<K>>(&mut self, term: &T) {
        scatter(&mut self.half, &mut self.ff_pairs, term, None);
    }

    /// [`Neighbours::scatter_ff_beside`] after a build with
    /// [`Records::InFirstPass`](super::Records::InFirstPass): each chunk first
    /// evaluates its pairs' records (as [`Neighbours::build`] would, the same bits) and the work
    /// beside first evaluates the fluid–wall pairs, so that the evaluation needs no parallel
    /// region of its own and a chunk's records are in its cache when its sums read them.
    pub fn scatter_ff_evaluating_beside<const K: usize, T: PairTerm<K>, R: Send>(
        &mut self,
        term: &T,
        (kernel, eta2): (&Wendland, f64),
        beside: impl FnOnce(WallFluid<'_>) -> R + Send,
    ) -> R {
        let pk = PairKernel::new(kernel, eta2);
        let (pf, pw) = (&self.pf[..], &self.pw[..]);
        let (half, ff) = (&mut self.half, &mut self.ff_pairs);
        let (fw, list, cand, src) = (
            &mut self.fw_pairs,
            &mut self.wf,
            &self.cand_wf,
            &self.wf_src,
        );
        blocks::join(
            || scatter(half, ff, term, Some((pf, pk))),
            || {
                fw.eval_all(pf, pw, pk);
                beside(WallFluid {
                    list,
                    cand,
                    src,
                    pairs: fw,
                })
            },
        )
        .1
    }

    /// [`Neighbours::scatter_ff`] and `beside`, which reads none of its sums, in one parallel
    /// region ([`blocks::join`]): a thread that is done with its share of one takes work of the
    /// other instead of waiting at a join. `beside` gets the step's wall–fluid list.
    pub fn scatter_ff_beside<const K: usize, T: PairTerm<K>, R: Send>(
        &mut self,
        term: &T,
        beside: impl FnOnce(WallFluid<'_>) -> R + Send,
    ) -> R {
        let wf = WallFluid {
            list: &mut self.wf,
            cand: &self.cand_wf,
            src: &self.wf_src,
            pairs: &self.fw_pairs,
        };
        let (half, pairs) = (&mut self.half, &mut self.ff_pairs);
        blocks::join(|| scatter(half, pairs, term, None), || beside(wf)).1
    }

    /// The sums of the last [`Neighbours::scatter_ff`] with `K` sums.
    pub fn ff_sums<const K: usize>(&self) -> HalfSums<'_, K> {
        sums(&self.half)
    }
}

/// The step's wall–fluid list, lent to the work beside a pass over the fluid–fluid pairs
/// ([`Neighbours::scatter_ff_beside`]).
pub(crate) struct WallFluid<'a> {
    list: &'a mut List,
    cand: &'a Cand,
    src: &'a [u32],
    pairs: &'a Pairs,
}

impl<'a> WallFluid<'a> {
    /// The list to be filled by the first pass that reads it ([`Neighbours::fused`]).
    pub fn fused(self) -> Fused<'a> {
        fused(self.list, self.cand, self.src, self.pairs)
    }

    /// The list as filled earlier in the step.
    pub fn list(self) -> &'a List {
        self.list
    }
}

/// One pass of `term` over the half pairs `pairs` of the layout `half`
/// ([`Neighbours::scatter_ff`]); with `eval`, the fluid positions and the kernel, each chunk
/// evaluates its pairs' records first.
fn scatter<const K: usize, T: PairTerm<K>>(
    half: &mut Half,
    pairs: &mut Pairs,
    term: &T,
    eval: Option<(&[[f64; 2]], PairKernel)>,
) {
    const { assert!(K <= MAX_SUMS) };
    let n = half.off.len().saturating_sub(1);
    let nchunks = n.div_ceil(CHUNK);
    let nfar = half.far.len() / MAX_SUMS;
    let val = SharedMut(pairs.val.as_mut_ptr());
    let pairs = &*pairs;
    let job = Chunks {
        term,
        n,
        off: &half.off,
        far_off: &half.far_off,
        b: &pairs.b,
        val,
        eval: eval.map(|(pf, pk)| (pairs, pf, pk)),
        far: SharedMut(half.far.as_mut_ptr().cast::<[f64; K]>()),
        nfar,
    };
    let span = half.span;
    let window = &mut half.window[..(CHUNK + nchunks * span) * K];
    // SAFETY: as `Half::slots`, mutable.
    let window = unsafe {
        std::slice::from_raw_parts_mut(window.as_mut_ptr().cast::<[f64; K]>(), window.len() / K)
    };
    let (before, window) = window.split_at_mut(CHUNK);
    before.fill([0.0; K]);
    window
        .par_chunks_mut(span)
        .enumerate()
        .with_min_len(blocks::min_len(nchunks))
        .for_each(|(k, win)| job.run(k, win));
}

/// One pass over the pairs, chunk by chunk.
struct Chunks<'a, const K: usize, T> {
    term: &'a T,
    /// Fluid particles.
    n: usize,
    off: &'a [u32],
    far_off: &'a [u32],
    b: &'a [u32],
    /// The pair records: chunk k reads (and with `eval` first writes) only those of its pairs.
    val: SharedMut<PairVal>,
    /// The pairs, the fluid positions and the kernel, when the chunks evaluate their records.
    eval: Option<(&'a Pairs, &'a [[f64; 2]], PairKernel)>,
    far: SharedMut<[f64; K]>,
    nfar: usize,
}

impl<const K: usize, T: PairTerm<K>> Chunks<'_, K, T> {
    /// The pairs of chunk k into its window `win` and its far slots (compiled for AVX when the
    /// CPU has it: the same operations, so the same bits, in wider registers).
    fn run(&self, k: usize, win: &mut [[f64; K]]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU supports AVX (checked just above).
            unsafe { self.run_avx(k, win) };
            return;
        }
        self.run_generic::<false>(k, win);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn run_avx(&self, k: usize, win: &mut [[f64; K]]) {
        self.run_generic::<true>(k, win);
    }

    /// `AVX`: compiled for AVX ([`PairTerm::pair4`]).
    #[inline(always)]
    fn run_generic<const AVX: bool>(&self, k: usize, win: &mut [[f64; K]]) {
        let &Chunks {
            term: &term,
            n,
            off,
            far_off,
            b,
            ref val,
            eval,
            far,
            nfar,
        } = self;
        win.fill([0.0; K]);
        let base = k * CHUNK;
        let (p0, p1) = (off[base] as usize, off[(base + CHUNK).min(n)] as usize);
        // SAFETY: the chunks' pair ranges are disjoint and within the records (the layout is
        // checked at the rebuild, `Half::consistent`); while the pass runs, only chunk k
        // touches its own range.
        let own = unsafe { std::slice::from_raw_parts_mut(val.get().add(p0), p1 - p0) };
        if let Some((pairs, pf, pk)) = eval {
            pairs.eval_run(p0, own, pf, pf, pk);
        }
        let val: &[PairVal] = own;
        let (mut next, end) = (far_off[k] as usize, (far_off[k + 1] as usize).min(nfar));
        // most chunks have every partner in their window: no slot check per pair there
        let all_near = far_off[k] == far_off[k + 1];
        for i in base..(base + CHUNK).min(n) {
            let pairs = off[i] as usize..off[i + 1] as usize;
            let acc = if all_near {
                pair_sums::<K, T, AVX>(&term, i, pairs, b, (p0, val), |j, tj| {
                    // SAFETY: a chunk without far slots has every partner j in its window,
                    // base <= j < base + span (`Half::consistent`), and `win` has span slots.
                    add(unsafe { win.get_unchecked_mut(j - base) }, tj)
                })
            } else {
                pair_sums::<K, T, AVX>(&term, i, pairs, b, (p0, val), |j, tj| {
                    // the partner's slot in the window (None beyond it: a far slot)
                    match win.get_mut(j.wrapping_sub(base)) {
                        Some(s) => add(s, tj),
                        None if next < end => {
                            // SAFETY: far slots far_off[k]..far_off[k + 1] belong to this chunk
                            // alone and are within the far sums (`next < end`).
                            unsafe { far.get().add(next).write(*tj) };
                            next += 1;
                        }
                        None => {}
                    }
                })
            };
            add(&mut win[i - base], &acc);
        }
    }
}

/// The sums of particle i over its pairs `pairs`, each partner's terms given to `partner`;
/// `val` holds the records of the pairs from `p0` on.
#[inline(always)]
fn pair_sums<const K: usize, T: PairTerm<K>, const AVX: bool>(
    term: &T,
    i: usize,
    pairs: std::ops::Range<usize>,
    b: &[u32],
    (p0, val): (usize, &[PairVal]),
    mut partner: impl FnMut(usize, &[f64; K]),
) -> [f64; K] {
    let own = term.own(i);
    let mut acc = [0.0; K];
    let mut pairs = pairs;
    if T::GROUPED {
        while pairs.len() >= 4 {
            let p = pairs.start;
            debug_assert!(p + 4 - p0 <= val.len());
            // SAFETY: as below, for the four pairs p..p + 4 of the range; a record is four
            // 4-byte words (`PairVal`, `repr(C)`).
            let (j, rec) = unsafe {
                (
                    std::array::from_fn(|q| at(b, p + q) as usize),
                    &*val.as_ptr().add(p - p0).cast::<[[f32; 4]; 4]>(),
                )
            };
            for (q, (ti, tj)) in term.pair4::<AVX>(&own, j, rec).iter().enumerate() {
                add(&mut acc, ti);
                partner(j[q], tj);
            }
            pairs.start += 4;
        }
    }
    for p in pairs {
        // SAFETY: pair indices are checked at the rebuild (`Neighbours::check_indices`,
        // `Half::consistent`).
        let (j, v) = unsafe { (at(b, p) as usize, at(val, p - p0)) };
        let (ti, tj) = term.pair(&own, j, v.w as f64, v.f as f64, v.c as f64);
        add(&mut acc, &ti);
        partner(j, &tj);
    }
    acc
}

/// The sums of the last pass over `half`.
pub(super) fn sums<const K: usize>(half: &Half) -> HalfSums<'_, K> {
    let (window, far) = half.slots::<K>();
    HalfSums {
        span: half.span,
        window,
        far,
        far_in_off: &half.far_in_off,
        far_in: &half.far_in,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Wendland;
    use crate::scene::Domain;

    /// A pass with a symmetric, an antisymmetric and a one-sided term.
    #[derive(Clone, Copy)]
    struct Probe<'a>(&'a [f64]);

    impl PairTerm<3> for Probe<'_> {
        type Own = f64;
        fn own(&self, i: usize) -> f64 {
            self.0[i]
        }
        fn pair(&self, &vi: &f64, j: usize, w: f64, f: f64, c: f64) -> ([f64; 3], [f64; 3]) {
            let vj = self.0[j];
            ([w, f * (vi - vj), c * vj], [w, f * (vj - vi), c * vi])
        }
    }

    /// The sums over the half pair list equal the sums over every particle's neighbours in the
    /// directed list, at one thread and at three, with particles in lattice order (a window
    /// shorter than two chunks, no far slots) and ordered at random (partners far apart in
    /// index: the far slots are used).
    #[test]
    fn half_pair_sums_match_the_directed_sums_for_any_order_and_thread_count() {
        check_half_pair_sums(false);
        check_half_pair_sums(true);
    }

    /// The explicit step's form, the lists built without the pair records and each chunk of
    /// the first pass evaluating its own ([`Neighbours::scatter_ff_evaluating_beside`]), gives
    /// the records and the sums of the build's evaluation followed by the pass, bit for bit, in
    /// lattice order and shuffled (far slots), at 1 and 3 threads; the records are poisoned
    /// with NaN before, so a chunk that did not evaluate its pairs shows.
    #[test]
    fn evaluating_in_the_pass_gives_the_bits_of_the_build() {
        for shuffled in [false, true] {
            let mut rnd = Rnd::new();
            let (mut nl, mut x, z) = jittered_lists(shuffled, &mut rnd);
            let n = x.len();
            let (h, eta2) = (0.013, 0.01 * 0.013 * 0.013);
            let kernel = Wendland::new(h);
            let v: Vec<f64> = (0..n).map(|_| rnd.next() - 0.5).collect();
            // moved by less than half the skin: the records change, the candidates stay
            for x in x.iter_mut() {
                *x += 0.02 * h * (rnd.next() - 0.5);
            }
            use crate::neighbours::Records;
            let build = |nl: &mut Neighbours, records| {
                nl.build(None, &x, &z, &[], &[], &kernel, records)
                    .expect("build")
            };
            build(&mut nl, Records::Now { eta2 });
            nl.scatter_ff(&Probe(&v));
            let bits = |nl: &Neighbours| {
                let sums = nl.ff_sums::<3>();
                let s: Vec<u64> = (0..n).flat_map(|i| sums.of(i)).map(f64::to_bits).collect();
                let r: Vec<[u32; 4]> = (nl.ff_pairs.val.iter())
                    .map(|v| [v.w.to_bits(), v.f.to_bits(), v.c.to_bits(), v.inside])
                    .collect();
                (s, r)
            };
            let want = bits(&nl);
            for threads in [1, 3] {
                let poison = PairVal {
                    w: f32::NAN,
                    f: f32::NAN,
                    c: f32::NAN,
                    inside: 7,
                };
                nl.ff_pairs.val.fill(poison);
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .expect("pool");
                pool.install(|| {
                    build(&mut nl, Records::InFirstPass);
                    nl.scatter_ff_evaluating_beside(&Probe(&v), (&kernel, eta2), |_| ())
                });
                assert!(bits(&nl) == want, "shuffled {shuffled}, {threads} threads");
            }
        }
    }

    /// A rebuild without the directed fluid–fluid list ([`Neighbours::keep_directed_ff`]`(false)`:
    /// each particle's candidates of a higher index only) gives the pairs, in the same order,
    /// and so the sums of a pass of the rebuild with it, bit for bit, in lattice order and
    /// shuffled; asking for the directed list again rebuilds it.
    #[test]
    fn the_rebuild_of_the_half_pairs_alone_gives_the_pairs_of_the_directed_one() {
        for shuffled in [false, true] {
            let mut rnd = Rnd::new();
            let (mut nl, x, z) = jittered_lists(shuffled, &mut rnd);
            let n = x.len();
            let kernel = Wendland::new(0.013);
            let v: Vec<f64> = (0..n).map(|_| rnd.next() - 0.5).collect();
            let pass = |nl: &mut Neighbours| {
                nl.scatter_ff(&Probe(&v));
                let sums = nl.ff_sums::<3>();
                let bits: Vec<u64> = (0..n).flat_map(|i| sums.of(i)).map(f64::to_bits).collect();
                (nl.ff_pairs.a.clone(), nl.ff_pairs.b.clone(), bits)
            };
            let directed = pass(&mut nl);
            let directed_list: Vec<usize> = (0..n).map(|i| nl.ff.of(i).len()).collect();
            nl.keep_directed_ff(false);
            nl.rebuild_candidates(&x, &z, &[], &[], &kernel)
                .expect("rebuild");
            nl.compact_all();
            assert!(
                nl.ff_src.is_empty() && nl.ff.off.is_empty(),
                "no directed list"
            );
            let half_only = pass(&mut nl);
            assert!(half_only == directed, "shuffled {shuffled}");
            nl.keep_directed_ff(true);
            let eta2 = 0.01 * 0.013 * 0.013;
            use crate::neighbours::Records;
            nl.build(
                Some(false),
                &x,
                &z,
                &[],
                &[],
                &kernel,
                Records::Now { eta2 },
            )
            .expect("build");
            nl.compact_all();
            let again: Vec<usize> = (0..n).map(|i| nl.ff.of(i).len()).collect();
            assert!(again == directed_list, "the directed list again");
        }
    }

    /// A deterministic generator of uniform numbers in [0, 1) (xorshift).
    pub(super) struct Rnd(u64);

    impl Rnd {
        pub(super) fn new() -> Rnd {
            Rnd(0x9e37_79b9_7f4a_7c15)
        }
        pub(super) fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Lists (built and compacted) of a jittered lattice of 60 x 23 particles at dp = 0.01 m,
    /// h = 0.013 m (more than 2 chunks, a partial last chunk), in lattice order (a window
    /// shorter than two chunks, no far slots: asserted) or shuffled (far slots used), with the
    /// positions.
    pub(super) fn jittered_lists(
        shuffled: bool,
        rnd: &mut Rnd,
    ) -> (Neighbours, Vec<f64>, Vec<f64>) {
        let (dp, h) = (0.01, 0.013);
        let (nx, nz) = (60, 23);
        let n = nx * nz;
        let mut order: Vec<usize> = (0..n).collect();
        for k in (1..n).rev().filter(|_| shuffled) {
            order.swap(k, (rnd.next() * (k + 1) as f64) as usize % (k + 1));
        }
        let (mut x, mut z) = (vec![0.0; n], vec![0.0; n]);
        for (k, &slot) in order.iter().enumerate() {
            x[slot] = (k % nx) as f64 * dp + 0.2 * dp * (rnd.next() - 0.5);
            z[slot] = (k / nx) as f64 * dp + 0.2 * dp * (rnd.next() - 0.5);
        }
        let kernel = Wendland::new(h);
        let domain = Domain {
            x0: -1.0,
            x1: 2.0,
            z0: -1.0,
            z1: 2.0,
        };
        let mut nl = Neighbours::new(n, (&[], &[]), &kernel, &domain).expect("lists");
        nl.build(
            None,
            &x,
            &z,
            &[],
            &[],
            &kernel,
            crate::neighbours::Records::Now { eta2: 0.01 * h * h },
        )
        .expect("build");
        nl.compact_all();
        if shuffled {
            assert!(nl.half.far_in.len() > 100, "far slots used");
        } else {
            assert!(
                nl.half.far_in.is_empty() && nl.half.span < WINDOW,
                "a short window"
            );
        }
        (nl, x, z)
    }

    fn check_half_pair_sums(shuffled: bool) {
        let mut rnd = Rnd::new();
        let (mut nl, x, _) = jittered_lists(shuffled, &mut rnd);
        let n = x.len();
        let v: Vec<f64> = (0..n).map(|_| rnd.next() - 0.5).collect();
        let mut runs = Vec::new();
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| nl.scatter_ff(&Probe(&v)));
            let sums = nl.ff_sums::<3>();
            runs.push((0..n).map(|i| sums.of(i)).collect::<Vec<_>>());
        }
        assert!(
            runs[0]
                .iter()
                .flatten()
                .zip(runs[1].iter().flatten())
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "the same bits at 1 and 3 threads"
        );
        let mut neighbours = 0;
        for i in 0..n {
            let mut want = [0.0; 3];
            for nb in nl.ff.of(i) {
                let j = nb.j as usize;
                let (w, f, c) = (nb.kernel(), nb.grad_factor(), nb.laplacian_factor());
                want[0] += w;
                want[1] += f * (v[i] - v[j]);
                want[2] += c * v[j];
                neighbours += 1;
            }
            let scale = nl
                .ff
                .of(i)
                .iter()
                .map(|nb| nb.kernel() + nb.grad_factor().abs() + nb.laplacian_factor())
                .sum::<f64>();
            for (k, (g, w)) in runs[0][i].iter().zip(want).enumerate() {
                assert!(
                    (g - w).abs() <= 1e-13 * scale,
                    "particle {i}, sum {k}: {g} against {w} over the directed list"
                );
            }
        }
        assert!(neighbours > 15 * n, "{neighbours} neighbours");
    }
}

#[cfg(test)]
mod pass_terms {
    use super::tests::{jittered_lists, Rnd};
    use crate::neighbours::{HalfSums, List};
    use crate::step::{correct::GradientPairs, predict::Viscous, pressure::PressurePairs};

    /// Largest |half-pair sum - directed sum| over every particle and sum of a pass, relative
    /// to the particle's sum of |terms| (the scale of the rounding of either order).
    fn worst<const K: usize>(
        half: HalfSums<'_, K>,
        ff: &List,
        term: impl Fn(usize, usize, f64, f64, f64) -> [f64; K],
    ) -> f64 {
        let mut worst: f64 = 0.0;
        for i in 0..ff.off.len() - 1 {
            let (mut sum, mut size) = ([0.0; K], [0.0; K]);
            for nb in ff.of(i) {
                let j = nb.j as usize;
                let t = term(i, j, nb.kernel(), nb.grad_factor(), nb.laplacian_factor());
                for k in 0..K {
                    sum[k] += t[k];
                    size[k] += t[k].abs();
                }
            }
            let got = half.of(i);
            for k in (0..K).filter(|&k| size[k] > 0.0) {
                worst = worst.max((got[k] - sum[k]).abs() / size[k]);
            }
        }
        worst
    }

    /// The three passes of the explicit step over the half pair list (the pressure pass's four
    /// sums, the correction's pressure gradient, the prediction's viscous sum) give each
    /// particle the sums of the directed form over its neighbours — the partner's term the
    /// exact counterpart of the particle's — to rounding: within 1e-14 of the sum of |terms|
    /// (n eps for up to 90 terms; measured: 3.6e-16 to 6.2e-16), in lattice order and shuffled
    /// (far slots). A wrong sign or particle in a partner's term gives O(1).
    #[test]
    fn each_pass_over_the_half_pairs_sums_the_directed_terms() {
        for shuffled in [false, true] {
            let mut rnd = Rnd::new();
            let (mut nl, x, z) = jittered_lists(shuffled, &mut rnd);
            let n = x.len();
            let mut v = || 0.1 * (rnd.next() - 0.5);
            let predicted: Vec<[f64; 4]> = (0..n).map(|i| [x[i], z[i], v(), v()]).collect();
            let (u, w): (Vec<f64>, Vec<f64>) = (0..n).map(|_| (v(), v())).unzip();
            let pressure: Vec<f64> = (0..n).map(|_| 2e4 * (v() + 0.05)).collect();
            let kc = 2e-3 / 1e6;
            let tol = 1e-14;

            nl.scatter_ff(&PressurePairs {
                predicted: &predicted,
                pressure: &pressure,
                kc,
            });
            let e = worst::<4>(nl.ff_sums(), &nl.ff, |i, j, w, f, c| {
                let ([xi, zi, ui, wi], [xj, zj, uj, wj]) = (predicted[i], predicted[j]);
                let div = ((ui - uj) * (xi - xj) + (wi - wj) * (zi - zj)) * f;
                [w, div, kc * c, kc * c * pressure[j]]
            });
            assert!(e < tol, "pressure pass (shuffled {shuffled}): {e:e}");
            let e_p = e;

            nl.scatter_ff(&GradientPairs {
                predicted: &predicted,
                pressure: &pressure,
            });
            let e = worst::<2>(nl.ff_sums(), &nl.ff, |i, j, _, f, _| {
                let s = (pressure[i] + pressure[j]) * f;
                let (pi, pj) = (predicted[i], predicted[j]);
                [s * (pi[0] - pj[0]), s * (pi[1] - pj[1])]
            });
            assert!(e < tol, "pressure gradient (shuffled {shuffled}): {e:e}");
            let e_g = e;

            nl.scatter_ff(&Viscous { u: &u, w: &w });
            let e = worst::<2>(nl.ff_sums(), &nl.ff, |i, j, _, _, c| {
                [-c * (u[i] - u[j]), -c * (w[i] - w[j])]
            });
            assert!(e < tol, "viscous sum (shuffled {shuffled}): {e:e}");
            println!(
                "shuffled {shuffled}: pressure {:.1e}, gradient {:.1e}, viscous {:.1e}",
                e_p, e_g, e
            );
        }
    }
}
