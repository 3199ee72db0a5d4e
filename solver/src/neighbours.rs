//! Cell-list neighbour search (cell size 2h) and the per-step neighbour lists: fluid–fluid,
//! fluid–wall and wall–fluid, each with the kernel value W and gradient factor (1/r) dW/dr of
//! the pair computed once per step and reused by every pass of the step
//! (docs/model.md#neighbour-lists-and-arithmetic).
//!
//! Pair quantities are symmetric, so each distinct candidate pair is evaluated once per step
//! (fluid–fluid pairs i < j; fluid–wall pairs serve both the fw and the wf lists), in
//! branch-free f32 blocks that vectorise (exact zeros beyond the support). The first pass of the
//! step that reads a list stores each particle's neighbours (its candidates within the support,
//! in candidate order) before summing over them ([`Fused`]): the lists are the same bits as
//! evaluating every directed pair. The explicit step's fluid–fluid sums visit the half pair list
//! instead, each pair once with both particles updated (module `half`, [`Neighbours::scatter_ff`]);
//! the fluid–fluid list is compacted only for the converged pressure step.
//! The passes load neighbour data unchecked ([`at`]); the indices are checked at every rebuild.
//!
//! Lists have a fixed capacity per particle (grown and rebuilt on overflow), so a build never
//! allocates in the steady state and each particle's list is written by one thread only:
//! results are bit-identical whatever the thread count.

use crate::kernel::Wendland;
use crate::memory::{self, OutOfMemory};
use crate::scene::Domain;
use rayon::prelude::*;
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};

mod half;
pub(crate) use half::{one_at_a_time, HalfSums, PairTerm};

/// Why the neighbour lists could not be built.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum BuildError {
    /// A fluid particle (at its list build position) is outside the simulated domain.
    Outside {
        index: usize,
        x: f64,
        z: f64,
        domain: Domain,
    },
    /// A particle has more candidates than any liquid packs into a kernel support (`after`: in
    /// a list of the candidates with a higher index only).
    Crowded {
        index: usize,
        cap: usize,
        after: bool,
    },
    /// The lists' memory was refused.
    Memory(OutOfMemory),
    /// An invariant of the lists failed (a defect, reported instead of a panic).
    Internal(&'static str),
}

impl fmt::Display for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BuildError::Outside {
                index,
                x,
                z,
                domain,
            } => write!(
                f,
                "fluid particle {index} at (x, z) = ({x}, {z}) m is outside the simulated domain \
                 ({domain}): the liquid left the tank or the step diverged"
            ),
            BuildError::Crowded { index, cap, after } => write!(
                f,
                "fluid particle {index} has more than {cap} neighbour candidates{} (the liquid \
                 at rest has about {}): the particles are packed far denser than any liquid, \
                 the step diverged",
                if *after { " of a higher index" } else { "" },
                if *after { 15 } else { 30 }
            ),
            BuildError::Memory(e) => write!(f, "neighbour lists: {e}"),
            BuildError::Internal(what) => write!(f, "neighbour lists: internal error: {what}"),
        }
    }
}

impl From<OutOfMemory> for BuildError {
    fn from(e: OutOfMemory) -> BuildError {
        BuildError::Memory(e)
    }
}

/// Side of a cell of the neighbour grid for the smoothing length h: the kernel support 2h plus
/// half the Verlet skin.
pub(crate) fn cell_size(h: f64) -> f64 {
    2.0 * h * (1.0 + 0.5 * SKIN_H)
}

/// Most candidates a particle may have (at h/dp = 2 the liquid at rest has about 61 within the
/// candidate radius): more means a divergence, not a liquid.
const MAX_CANDIDATES: usize = 512;

/// One neighbour: its index and the pair's kernel quantities, stored in f32 (16 bytes a pair,
/// so a step's lists stay in cache; sums are accumulated in f64).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Nb {
    /// Index of the neighbour (fluid or wall array, by list).
    pub j: u32,
    w: f32,
    f: f32,
    c: f32,
}

impl Nb {
    /// Kernel value W(r_ij) (1/m2).
    #[inline]
    pub fn kernel(&self) -> f64 {
        self.w as f64
    }
    /// Gradient factor (1/r) dW/dr (1/m4), so grad_i W_ij = x_ij times it.
    #[inline]
    pub fn grad_factor(&self) -> f64 {
        self.f as f64
    }
    /// Laplacian factor -x_ij . grad_i W_ij / (r^2 + eta^2) > 0 (1/m4), the pair weight of the
    /// viscous term and the PPE (docs/model.md#d4-laplacian-and-viscosity).
    #[inline]
    pub fn laplacian_factor(&self) -> f64 {
        self.c as f64
    }
}

/// Compressed neighbour lists: particle i owns slots `off[i]..off[i+1]` (its candidate count)
/// of which the first `count[i]` are neighbours within the kernel support.
#[derive(Default)]
pub(crate) struct List {
    off: Vec<u32>,
    count: Vec<u32>,
    nb: Vec<Nb>,
}

impl List {
    /// Empty, its memory kept: the list of a family the candidate rebuild does not fill.
    fn clear(&mut self) {
        self.off.clear();
        self.count.clear();
        self.nb.clear();
    }

    /// Neighbours of particle i.
    #[inline]
    pub fn of(&self, i: usize) -> &[Nb] {
        let a = self.off[i] as usize;
        &self.nb[a..a + self.count[i] as usize]
    }
}

/// Element `j` of a per-particle array, without the bounds check (the passes' neighbour loads).
///
/// # Safety
/// `j < a.len()`. This holds for every index a neighbour list yields into the arrays of the
/// point set it was built for (fluid or walls: the solver's per-particle arrays keep their length
/// for its lifetime), and for the pair indices of the lists: both are checked at every candidate
/// rebuild ([`Neighbours::rebuild_candidates`]).
#[inline(always)]
pub(crate) unsafe fn at<T: Copy>(a: &[T], j: usize) -> T {
    debug_assert!(j < a.len());
    // SAFETY: the caller's contract.
    unsafe { *a.get_unchecked(j) }
}

/// Raw pointer that may be shared across threads: each thread writes a disjoint range.
#[derive(Clone, Copy)]
struct SharedMut<T>(*mut T);
unsafe impl<T> Send for SharedMut<T> {}
unsafe impl<T> Sync for SharedMut<T> {}

impl<T> SharedMut<T> {
    /// The pointer (a method, so closures capture the whole Sync wrapper).
    fn get(&self) -> *mut T {
        self.0
    }
}

/// Uniform grid over a bounding box with counting-sorted particle indices.
#[derive(Default)]
struct Grid {
    x0: f64,
    z0: f64,
    inv: f64,
    nx: usize,
    nz: usize,
    start: Vec<u32>,
    idx: Vec<u32>,
    cell: Vec<u32>,
    /// Coordinates in cell order, so that a row of cells is one contiguous run.
    sx: Vec<f64>,
    sz: Vec<f64>,
    fill: Vec<u32>,
}

impl Grid {
    /// Reserve the memory of any build of `n` points inside `domain` (the cell offsets for the
    /// whole domain), so that builds allocate nothing.
    fn reserve(&mut self, n: usize, domain: &Domain, cell_size: f64) -> Result<(), OutOfMemory> {
        let cols = ((domain.x1 - domain.x0) / cell_size) as usize + 4;
        let rows = ((domain.z1 - domain.z0) / cell_size) as usize + 4;
        let cells = cols.saturating_mul(rows);
        memory::reserve(&mut self.start, cells + 1, "the neighbour grid")?;
        memory::reserve(&mut self.fill, cells, "the neighbour grid")?;
        for v in [&mut self.cell, &mut self.idx] {
            memory::reserve(v, n, "the neighbour grid")?;
        }
        for v in [&mut self.sx, &mut self.sz] {
            memory::reserve(v, n, "the neighbour grid")?;
        }
        Ok(())
    }

    /// Sort the points (x, z) into cells over their bounding box; a point outside `domain` (or
    /// not finite) is an error, so the grid never covers more than the domain.
    fn build(
        &mut self,
        x: &[f64],
        z: &[f64],
        cell_size: f64,
        domain: &Domain,
    ) -> Result<(), BuildError> {
        let (mut xmin, mut xmax, mut zmin, mut zmax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (p, (&a, &b)) in x.iter().zip(z).enumerate() {
            if !domain.contains(a, b) {
                return Err(BuildError::Outside {
                    index: p,
                    x: a,
                    z: b,
                    domain: *domain,
                });
            }
            xmin = xmin.min(a);
            xmax = xmax.max(a);
            zmin = zmin.min(b);
            zmax = zmax.max(b);
        }
        self.x0 = xmin - cell_size;
        self.z0 = zmin - cell_size;
        self.inv = 1.0 / cell_size;
        self.nx = ((xmax - self.x0) * self.inv) as usize + 2;
        self.nz = ((zmax - self.z0) * self.inv) as usize + 2;
        let nc = self.nx * self.nz;
        self.start.clear();
        memory::resize(&mut self.start, nc + 1, 0, "the neighbour grid")?;
        memory::resize(&mut self.cell, x.len(), 0, "the neighbour grid")?;
        memory::resize(&mut self.idx, x.len(), 0, "the neighbour grid")?;
        for p in 0..x.len() {
            let c = self.cell_of(x[p], z[p]);
            self.cell[p] = c as u32;
            self.start[c + 1] += 1;
        }
        for c in 0..nc {
            self.start[c + 1] += self.start[c];
        }
        // stable scatter (deterministic order within a cell)
        self.fill.clear();
        memory::reserve(&mut self.fill, nc, "the neighbour grid")?;
        self.fill.extend_from_slice(&self.start[..nc]);
        memory::resize(&mut self.sx, x.len(), 0.0, "the neighbour grid")?;
        memory::resize(&mut self.sz, x.len(), 0.0, "the neighbour grid")?;
        for p in 0..x.len() {
            let c = self.cell[p] as usize;
            let k = self.fill[c] as usize;
            self.idx[k] = p as u32;
            self.sx[k] = x[p];
            self.sz[k] = z[p];
            self.fill[c] += 1;
        }
        Ok(())
    }

    #[inline]
    fn coords(&self, x: f64, z: f64) -> (i64, i64) {
        (
            ((x - self.x0) * self.inv).floor() as i64,
            ((z - self.z0) * self.inv).floor() as i64,
        )
    }

    #[inline]
    fn cell_of(&self, x: f64, z: f64) -> usize {
        let (i, k) = self.coords(x, z);
        (k.clamp(0, self.nz as i64 - 1) as usize) * self.nx
            + i.clamp(0, self.nx as i64 - 1) as usize
    }

    /// Visit the particles of the 3x3 cells around (x, z) as (index, x, z), row by row.
    #[inline]
    fn for_near(&self, x: f64, z: f64, mut visit: impl FnMut(usize, f64, f64)) {
        let (ci, ck) = self.coords(x, z);
        for k in (ck - 1).max(0)..=(ck + 1).min(self.nz as i64 - 1) {
            let row = k as usize * self.nx;
            let i0 = (ci - 1).max(0) as usize;
            let i1 = (ci + 1).min(self.nx as i64 - 1);
            if i1 < i0 as i64 {
                continue;
            }
            let (a, b) = (
                self.start[row + i0] as usize,
                self.start[row + i1 as usize + 1] as usize,
            );
            for k in a..b {
                visit(self.idx[k] as usize, self.sx[k], self.sz[k]);
            }
        }
    }
}

/// When [`Neighbours::build`] evaluates the pair records (W, (1/r) dW/dr, the Laplacian factor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Records {
    /// In the build, with the Laplacian's η² (m²).
    Now {
        /// η² of the Laplacian factor (m²).
        eta2: f64,
    },
    /// In the step's first pass over the pairs ([`Neighbours::scatter_ff_evaluating_beside`]),
    /// which must follow before anything reads them.
    InFirstPass,
}

/// All neighbour lists of one step, plus the grids they were found with.
pub(crate) struct Neighbours {
    fluid_grid: Grid,
    wall_grid: Grid,
    /// Fluid–fluid candidates: every other fluid particle while the directed list is kept,
    /// else only those of a higher index ([`Neighbours::keep_directed_ff`]).
    cand_ff: Cand,
    cand_fw: Cand,
    cand_wf: Cand,
    /// Distinct fluid–fluid candidate pairs (i < j) and, per ff candidate slot of the directed
    /// list (when it is kept; else empty), its pair.
    ff_pairs: Pairs,
    ff_src: Vec<u32>,
    /// The fluid–fluid pairs as the half-pair passes visit them, with their sums.
    half: half::Half,
    /// Fluid–wall candidate pairs, one per fw candidate slot (fw_src is the identity), and per
    /// wf candidate slot the same pair seen from the fluid side.
    fw_pairs: Pairs,
    fw_src: Vec<u32>,
    wf_src: Vec<u32>,
    xc: Vec<f64>,
    zc: Vec<f64>,
    /// Fluid positions of the current build and the wall positions, as [x, z] (one load a point).
    pf: Vec<[f64; 2]>,
    pw: Vec<[f64; 2]>,
    /// Where fluid particles may be: the fluid grid never extends beyond it.
    domain: Domain,
    /// A rebuild failed: the lists are unusable and the next build rebuilds them.
    stale: bool,
    /// Whether the rebuilds keep the directed fluid–fluid list [`Neighbours::ff`]
    /// ([`Neighbours::keep_directed_ff`]).
    directed_ff: bool,
    /// Fluid particle → fluid neighbours (self excluded).
    pub ff: List,
    /// Fluid particle → wall neighbours.
    pub fw: List,
    /// Wall particle → fluid neighbours.
    pub wf: List,
}

/// Candidate lists (Verlet lists): neighbours within 2h + skin, reused while no particle has
/// moved more than skin/2 since they were built. Gathered into fixed-capacity scratch, then
/// compressed (rare: only at a rebuild).
#[derive(Default)]
struct Cand {
    cap: usize,
    count: Vec<u32>,
    scratch: Vec<u32>,
    off: Vec<u32>,
    j: Vec<u32>,
}

impl Cand {
    fn new(n: usize, cap: usize) -> Result<Cand, OutOfMemory> {
        Ok(Cand {
            cap,
            count: memory::filled(n, 0, "the neighbour candidate lists")?,
            scratch: memory::filled(n.saturating_mul(cap), 0, "the neighbour candidate lists")?,
            off: memory::filled(n + 1, 0, "the neighbour candidate lists")?,
            j: Vec::new(),
        })
    }
    #[inline]
    fn of(&self, i: usize) -> &[u32] {
        &self.j[self.off[i] as usize..self.off[i + 1] as usize]
    }
    fn compress(&mut self) -> Result<(), OutOfMemory> {
        let total: usize = self.count.iter().map(|&c| c as usize).sum();
        self.j.clear();
        memory::reserve(&mut self.j, total, "the neighbour candidate lists")?;
        for i in 0..self.count.len() {
            self.off[i] = self.j.len() as u32;
            self.j.extend_from_slice(
                &self.scratch[i * self.cap..i * self.cap + self.count[i] as usize],
            );
        }
        self.off[self.count.len()] = self.j.len() as u32;
        Ok(())
    }
}

/// Which points of the grid a candidate list keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scan {
    /// Every point within the radius (lists of one point set against another).
    All,
    /// Every other point of the same set (the directed fluid–fluid lists).
    Others,
    /// The points of the same set with a higher index: each fluid–fluid pair i < j once, in
    /// i's list, in the order the directed list has them.
    After,
}

impl Scan {
    /// Whether point j of the grid is kept in the list of point i (before the distance check).
    #[inline(always)]
    fn keeps(self, i: usize, j: usize) -> bool {
        match self {
            Scan::All => true,
            Scan::Others => j != i,
            Scan::After => j > i,
        }
    }
}

/// Fill candidate lists of the points (px, pz) from `grid` within radius `rc`, the points `scan`
/// keeps: `Ok(None)`, or `Ok(Some(i))` when particle i (the first) has more candidates than the
/// lists' capacity.
fn gather(
    cand: &mut Cand,
    px: &[f64],
    pz: &[f64],
    grid: &Grid,
    rc: f64,
    scan: Scan,
) -> Result<Option<usize>, OutOfMemory> {
    let rc2 = rc * rc;
    let cap = cand.cap;
    let overflow = std::sync::atomic::AtomicUsize::new(usize::MAX);
    cand.scratch
        .par_chunks_mut(cap)
        .zip(cand.count.par_iter_mut())
        .enumerate()
        .with_min_len(crate::blocks::grain(px.len(), 64))
        .for_each(|(i, (slots, count))| {
            let (xi, zi) = (px[i], pz[i]);
            let mut n = 0usize;
            grid.for_near(xi, zi, |j, xj, zj| {
                if !scan.keeps(i, j) {
                    return;
                }
                let dx = xi - xj;
                let dz = zi - zj;
                if dx * dx + dz * dz < rc2 {
                    if n < cap {
                        slots[n] = j as u32;
                    }
                    n += 1;
                }
            });
            if n > cap {
                overflow.fetch_min(i, Ordering::Relaxed);
            }
            *count = n.min(cap) as u32;
        });
    match overflow.into_inner() {
        usize::MAX => {
            cand.compress()?;
            Ok(None)
        }
        i => Ok(Some(i)),
    }
}

/// Candidate lists of (px, pz) from `grid` (the points `scan` keeps), grown by half until every
/// particle's candidates fit (up to [`MAX_CANDIDATES`]); lists left empty by an earlier failure
/// start again at `initial_cap`.
fn gather_all(
    cand: &mut Cand,
    initial_cap: usize,
    (px, pz): (&[f64], &[f64]),
    grid: &Grid,
    rc: f64,
    scan: Scan,
) -> Result<(), BuildError> {
    if cand.cap == 0 || cand.count.len() != px.len() {
        *cand = Cand::new(px.len(), initial_cap)?;
    }
    while let Some(worst) = gather(cand, px, pz, grid, rc, scan)? {
        let (n, cap) = (cand.count.len(), cand.cap * 3 / 2);
        if cap > MAX_CANDIDATES {
            return Err(BuildError::Crowded {
                index: worst,
                cap: cand.cap,
                after: scan == Scan::After,
            });
        }
        // the old lists go first: both at once would double the peak of memory
        *cand = Cand::default();
        *cand = Cand::new(n, cap)?;
    }
    Ok(())
}

/// One pair per candidate slot of `cand`, in slot order: (i, j) for each candidate j of point i.
fn pairs_of_lists(pairs: &mut Pairs, cand: &Cand) -> Result<(), OutOfMemory> {
    let what = "the neighbour pairs";
    pairs.a.clear();
    pairs.b.clear();
    memory::reserve(&mut pairs.a, cand.j.len(), what)?;
    memory::reserve(&mut pairs.b, cand.j.len(), what)?;
    for i in 0..cand.count.len() {
        let n = cand.of(i).len();
        pairs.a.extend(std::iter::repeat_n(i as u32, n));
    }
    pairs.b.extend_from_slice(&cand.j);
    memory::resize(&mut pairs.val, pairs.a.len(), PairVal::default(), what)
}

/// Pair quantities of one candidate pair, evaluated once per step for both directions
/// (W, (1/r) dW/dr and the Laplacian factor are symmetric in i, j: r_ij = r_ji exactly).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(16))]
struct PairVal {
    w: f32,
    f: f32,
    c: f32,
    /// 1 when r_ij < 2h (the pair is a neighbour this step: f != 0), else 0 (and w = f = c = 0).
    inside: u32,
}

/// The distinct candidate pairs of a list family: pair p joins `a[p]` (of the point set P) and
/// `b[p]` (of the point set Q), with its quantities of the current step in `val[p]`.
#[derive(Default)]
struct Pairs {
    a: Vec<u32>,
    b: Vec<u32>,
    val: Vec<PairVal>,
}

/// Pairs evaluated together (straight-line, vectorisable block).
const EVAL_BLOCK: usize = 64;

impl Pairs {
    /// Length of the runs of pairs of one thread block (`crate::blocks`), whole evaluation
    /// blocks.
    fn run_len(&self) -> usize {
        crate::blocks::min_len(self.val.len())
            .div_ceil(EVAL_BLOCK)
            .max(1)
            * EVAL_BLOCK
    }

    /// Evaluate every pair into its record at the positions P (points a) and Q (points b).
    fn eval_all(&mut self, p: &[[f64; 2]], q: &[[f64; 2]], pk: PairKernel) {
        let mut val = std::mem::take(&mut self.val);
        self.eval_run(0, &mut val, p, q, pk);
        self.val = val;
    }

    /// Evaluate the pairs `p0..p0 + vals.len()` into `vals` at the positions P = [x, z]
    /// (points a) and Q (points b) (D1, D2, D4 geometry).
    fn eval_run(
        &self,
        p0: usize,
        vals: &mut [PairVal],
        p: &[[f64; 2]],
        q: &[[f64; 2]],
        pk: PairKernel,
    ) {
        let (a, b) = (&self.a[p0..p0 + vals.len()], &self.b[p0..p0 + vals.len()]);
        // block scratch, initialised once per run (a short last block keeps stale, finite
        // values in its unused tail)
        let mut r2 = [0.0f64; EVAL_BLOCK];
        let mut tail = [PairVal::default(); EVAL_BLOCK];
        for ((vals, a), b) in vals
            .chunks_mut(EVAL_BLOCK)
            .zip(a.chunks(EVAL_BLOCK))
            .zip(b.chunks(EVAL_BLOCK))
        {
            // split in a gather loop and a straight-line loop over the block, so that
            // the long sqrt/div latency chains of independent pairs overlap (and vectorise)
            for ((r2, &i), &j) in r2.iter_mut().zip(a).zip(b) {
                // SAFETY: pair ends are checked at the rebuild (`Neighbours::check_indices`).
                let ([xi, zi], [xj, zj]) = unsafe { (at(p, i as usize), at(q, j as usize)) };
                let dx = xi - xj;
                let dz = zi - zj;
                *r2 = dx * dx + dz * dz;
            }
            // a whole block is written in place (the evaluation stores the pair records
            // directly, interleaved); the short last block goes through the scratch
            match <&mut [PairVal; EVAL_BLOCK]>::try_from(&mut *vals) {
                Ok(block) => eval_block(&r2, pk, block),
                Err(_) => {
                    eval_block(&r2, pk, &mut tail);
                    vals.copy_from_slice(&tail[..vals.len()]);
                }
            }
        }
    }
}

/// Evaluate every fluid–fluid pair (`ff`, at the fluid positions `pf`) and every fluid–wall
/// pair (`fw`, fluid `pf` against walls `pw`) in one parallel loop: one contiguous run of pairs
/// of each family per thread block (pairs are in fluid particle order, so a block of pairs
/// belongs to the thread that handles those particles, `crate::blocks`).
fn eval_pairs(
    ff: &mut Pairs,
    fw: &mut Pairs,
    (pf, pw): (&[[f64; 2]], &[[f64; 2]]),
    kernel: &Wendland,
    eta2: f64,
) {
    let pk = PairKernel::new(kernel, eta2);
    let (ff_len, fw_len) = (ff.run_len(), fw.run_len());
    let (nff, nfw) = (ff.val.len(), fw.val.len());
    let runs = nff.div_ceil(ff_len).max(nfw.div_ceil(fw_len));
    let (ffv, fwv) = (
        SharedMut(ff.val.as_mut_ptr()),
        SharedMut(fw.val.as_mut_ptr()),
    );
    let (ff, fw) = (&*ff, &*fw);
    (0..runs).into_par_iter().with_min_len(1).for_each(|k| {
        for (pairs, len, n, v, q) in [(ff, ff_len, nff, ffv, pf), (fw, fw_len, nfw, fwv, pw)] {
            let (a, e) = ((k * len).min(n), ((k + 1) * len).min(n));
            // SAFETY: the runs k * len..(k + 1) * len of one family are disjoint, and the
            // values are borrowed exclusively by this function.
            let vals = unsafe { std::slice::from_raw_parts_mut(v.get().add(a), e - a) };
            pairs.eval_run(a, vals, pf, q, pk);
        }
    });
}

/// The kernel's constants in f32, for the pair evaluation (D1, D2, D4 geometry).
#[derive(Clone, Copy)]
struct PairKernel {
    inv_h: f32,
    alpha: f32,
    /// -5 alpha / h^2: (1/r) dW/dr = grad * (1 - q/2)^3.
    grad: f32,
    eta2: f32,
}

impl PairKernel {
    fn new(kernel: &Wendland, eta2: f64) -> PairKernel {
        let (w0, f0) = kernel.w_and_grad(0.0);
        PairKernel {
            inv_h: (1.0 / kernel.h) as f32,
            alpha: w0 as f32,
            grad: f0 as f32,
            eta2: eta2 as f32,
        }
    }
}

/// W, (1/r) dW/dr and the Laplacian factor of a block of squared distances into its pair
/// records, exactly zero beyond the support (the block is evaluated branch-free and stored
/// interleaved, record by record, in one vectorised loop).
///
/// In f32 (the precision the lists store; measured: −10 % of the step against the f64
/// evaluation rounded to f32, whose values differ by a few ulp of f32).
#[inline]
fn eval_block(r2: &[f64; EVAL_BLOCK], k: PairKernel, out: &mut [PairVal; EVAL_BLOCK]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX (checked just above).
        unsafe { eval_block_avx(r2, k, out) };
        return;
    }
    eval_block_generic(r2, k, out);
}

/// [`eval_block_generic`] compiled with AVX (8 pairs a vector instruction; sqrt, division and
/// conversion are correctly rounded either way, so the results are the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn eval_block_avx(r2: &[f64; EVAL_BLOCK], k: PairKernel, out: &mut [PairVal; EVAL_BLOCK]) {
    eval_block_generic(r2, k, out);
}

#[inline(always)]
fn eval_block_generic(r2: &[f64; EVAL_BLOCK], k: PairKernel, out: &mut [PairVal; EVAL_BLOCK]) {
    for (v, &r2) in out.iter_mut().zip(r2) {
        let r2 = r2 as f32;
        let q = (r2.sqrt() * k.inv_h).min(2.0);
        let t = 1.0 - 0.5 * q;
        let t3 = t * t * t;
        let f = k.grad * t3;
        *v = PairVal {
            w: k.alpha * t3 * t * (2.0 * q + 1.0),
            f,
            c: -r2 * f / (r2 + k.eta2),
            // all three are exactly zero unless f is not (beyond the support)
            inside: (f != 0.0) as u32,
        };
    }
}

/// A list family whose compaction (the candidates within the support, with their pair
/// quantities) is fused into the first pass of the step that reads it: the visit of a particle
/// stores its neighbours (for this pass and the later ones) and then hands them to the pass
/// (pairs outside the support carry exact zeros, so leaving them out changes no sum).
pub(crate) struct Fused<'a> {
    cand: &'a Cand,
    src: &'a [u32],
    val: &'a [PairVal],
    nb: SharedMut<Nb>,
    count: SharedMut<u32>,
}

// SAFETY: the raw pointers refer to the list, borrowed exclusively for 'a; [`Fused::visit`]
// writes only the slots of the particle it visits.
unsafe impl Sync for Fused<'_> {}

impl Fused<'_> {
    /// Store i's neighbours (its candidates within the support, in candidate order) in the
    /// list, then visit them in list order as (j, W, (1/r) dW/dr, Laplacian factor).
    ///
    /// A candidate beyond the support would add exact zeros to a pass's sums (W, the gradient
    /// and the Laplacian factor are all zero there), so a sum over the neighbours is the same
    /// bits as the sum over every candidate; the compaction runs in its own tight loop and the
    /// pass's arithmetic only over the neighbours.
    ///
    /// # Safety
    /// No two threads may visit the same i at the same time (each pass visits every particle
    /// once, from the thread that owns it).
    #[inline]
    pub unsafe fn visit(&self, i: usize, mut f: impl FnMut(usize, f64, f64, f64)) {
        let (a, e) = (self.cand.off[i] as usize, self.cand.off[i + 1] as usize);
        let nb = self.nb.get();
        let mut k = a;
        for (&j, &p) in self.cand.j[a..e].iter().zip(&self.src[a..e]) {
            // SAFETY: pair indices are checked at the rebuild (`Neighbours::check_indices`).
            let v = unsafe { at(self.val, p as usize) };
            // SAFETY: slots a..e belong to particle i alone and k <= the current slot < e.
            unsafe {
                nb.add(k).write(Nb {
                    j,
                    w: v.w,
                    f: v.f,
                    c: v.c,
                })
            };
            k += v.inside as usize;
        }
        // SAFETY: count[i] belongs to particle i alone.
        unsafe { self.count.get().add(i).write((k - a) as u32) };
        // SAFETY: slots a..k belong to particle i alone and were written just above.
        let list = unsafe { std::slice::from_raw_parts(nb.add(a), k - a) };
        for n in list {
            f(n.j as usize, n.w as f64, n.f as f64, n.c as f64);
        }
    }
}

/// Size `list` for the candidate lists `cand` (after a candidate rebuild).
fn size_list(list: &mut List, cand: &Cand) -> Result<(), OutOfMemory> {
    let n = cand.count.len();
    list.off.clear();
    memory::reserve(&mut list.off, n + 1, "the neighbour lists")?;
    list.off.extend_from_slice(&cand.off);
    memory::resize(&mut list.count, n, 0, "the neighbour lists")?;
    memory::resize(
        &mut list.nb,
        cand.j.len(),
        Nb::default(),
        "the neighbour lists",
    )
}

/// The fused compaction of `list` (sized by [`size_list`] at the candidate rebuild) for the
/// first pass of the step.
fn fused<'a>(list: &'a mut List, cand: &'a Cand, src: &'a [u32], pairs: &'a Pairs) -> Fused<'a> {
    assert!(
        list.off.len() == cand.off.len() && list.nb.len() == cand.j.len(),
        "neighbour lists sized at the candidate rebuild"
    );
    Fused {
        cand,
        src,
        val: &pairs.val,
        nb: SharedMut(list.nb.as_mut_ptr()),
        count: SharedMut(list.count.as_mut_ptr()),
    }
}

/// Slot of `target` in the candidate list `list` of one particle (candidate lists are
/// symmetric, so it exists; `None` would be a defect, reported by the rebuild).
#[inline]
fn find(list: &[u32], target: u32) -> Option<u32> {
    list.iter().position(|&j| j == target).map(|k| k as u32)
}

/// The candidate build positions that the fluid positions of the next build are checked
/// against (from [`Neighbours::for_prediction`]).
#[derive(Clone, Copy)]
pub(crate) struct Moves<'a> {
    xc: &'a [f64],
    zc: &'a [f64],
    lim2: f64,
    stale: bool,
}

impl Moves<'_> {
    /// Pack particle i's position (x, z) into its slot `p` of the packed positions; true when the
    /// candidates must be rebuilt for it (moved more than skin/2 since their build, not finite,
    /// or lists stale).
    #[inline]
    pub fn record(&self, i: usize, p: &mut [f64; 2], x: f64, z: f64) -> bool {
        *p = [x, z];
        let (dx, dz) = (x - self.xc[i], z - self.zc[i]);
        let d2 = dx * dx + dz * dz;
        self.stale || d2 > self.lim2 || d2.is_nan()
    }
}

/// Verlet skin as a fraction of the smoothing length.
const SKIN_H: f64 = 0.2;

impl Neighbours {
    /// Empty lists sized for `nf` fluid and `nw` wall particles, with the static wall grid and
    /// the fluid grid's memory for the whole `domain` (allocated fallibly; the walls are inside
    /// the domain).
    pub fn new(
        nf: usize,
        (wx, wz): (&[f64], &[f64]),
        kernel: &Wendland,
        domain: &Domain,
    ) -> Result<Neighbours, BuildError> {
        let nw = wx.len();
        let rc = kernel.support() * (1.0 + 0.5 * SKIN_H);
        let mut wall_grid = Grid::default();
        if nw > 0 {
            wall_grid.build(wx, wz, rc, domain)?;
        }
        let mut fluid_grid = Grid::default();
        fluid_grid.reserve(nf, domain, rc)?;
        let what = "the neighbour lists";
        Ok(Neighbours {
            fluid_grid,
            wall_grid,
            cand_ff: Cand::new(nf, 48)?,
            cand_fw: Cand::new(nf, 32)?,
            cand_wf: Cand::new(nw, 32)?,
            ff_pairs: Pairs::default(),
            ff_src: Vec::new(),
            half: half::Half::default(),
            fw_pairs: Pairs::default(),
            fw_src: Vec::new(),
            wf_src: Vec::new(),
            ff: List::default(),
            fw: List::default(),
            wf: List::default(),
            pf: memory::filled(nf, [0.0; 2], what)?,
            pw: memory::collect(wx.iter().zip(wz).map(|(&x, &z)| [x, z]), what)?,
            xc: memory::filled(nf, f64::NAN, what)?,
            zc: memory::filled(nf, f64::NAN, what)?,
            domain: *domain,
            stale: true,
            directed_ff: true,
        })
    }

    /// Whether the candidate rebuilds keep the directed fluid–fluid list [`Neighbours::ff`]
    /// (each particle's fluid neighbours, which the converged pressure step's solver and its
    /// shifting read; the default) or only the pairs i < j that the passes over the half pairs
    /// visit: then a rebuild gathers each particle's candidates of a higher index only, half
    /// the distance checks, and finds no partner's slot for each pair (the same pairs, in the
    /// same order, so the same bits). Takes effect at the next rebuild; asking for the
    /// directed list again marks the lists for a rebuild.
    pub fn keep_directed_ff(&mut self, keep: bool) {
        if keep && !self.directed_ff {
            self.stale = true;
        }
        self.directed_ff = keep;
    }

    /// Positions at which the candidate lists were last built (part of the solver state).
    pub fn candidate_positions(&self) -> (&[f64], &[f64]) {
        (&self.xc, &self.zc)
    }

    /// Rebuild the candidate lists at (xc, zc) (used after a state restore). A position
    /// outside the domain, too many candidates or refused memory is an error; the lists are
    /// then unusable until a rebuild succeeds.
    pub fn rebuild_candidates(
        &mut self,
        xc: &[f64],
        zc: &[f64],
        wx: &[f64],
        wz: &[f64],
        kernel: &Wendland,
    ) -> Result<(), BuildError> {
        // the build positions are recorded only by a successful rebuild; until then the lists
        // are stale and the next build rebuilds them
        self.stale = true;
        let rc = kernel.support() * (1.0 + 0.5 * SKIN_H);
        self.fluid_grid.build(xc, zc, rc, &self.domain)?;
        let scan = if self.directed_ff {
            Scan::Others
        } else {
            Scan::After
        };
        gather_all(&mut self.cand_ff, 48, (xc, zc), &self.fluid_grid, rc, scan)?;
        if self.directed_ff {
            self.pair_ff()?;
            size_list(&mut self.ff, &self.cand_ff)?;
        } else {
            // each list holds its particle's pairs i < j, in the order of the directed list
            pairs_of_lists(&mut self.ff_pairs, &self.cand_ff)?;
            self.ff_src.clear();
            self.ff.clear();
        }
        self.half.layout(&self.ff_pairs, xc.len())?;
        if !wx.is_empty() {
            let (fluid, walls) = (&self.fluid_grid, &self.wall_grid);
            gather_all(&mut self.cand_fw, 32, (xc, zc), walls, rc, Scan::All)?;
            gather_all(&mut self.cand_wf, 32, (wx, wz), fluid, rc, Scan::All)?;
            self.pair_fw()?;
        }
        size_list(&mut self.fw, &self.cand_fw)?;
        size_list(&mut self.wf, &self.cand_wf)?;
        self.check_indices(xc.len(), wx.len())?;
        self.xc.copy_from_slice(xc);
        self.zc.copy_from_slice(zc);
        self.stale = false;
        Ok(())
    }

    /// The invariant behind the unchecked loads ([`at`]): every candidate indexes its point set
    /// (nf fluid, nw wall particles), every slot its pair, every pair its two points.
    fn check_indices(&self, nf: usize, nw: usize) -> Result<(), BuildError> {
        let within = |v: &[u32], n: usize| v.iter().all(|&j| (j as usize) < n);
        let (ff, fw) = (&self.ff_pairs, &self.fw_pairs);
        let ok = within(&self.cand_ff.j, nf)
            && within(&self.cand_fw.j, nw)
            && within(&self.cand_wf.j, nf)
            && within(&self.ff_src, ff.val.len())
            && within(&self.fw_src, fw.val.len())
            && within(&self.wf_src, fw.val.len())
            && within(&ff.a, nf)
            && within(&ff.b, nf)
            && self.half.consistent(ff)
            && within(&fw.a, nf)
            && within(&fw.b, nw)
            && self.pf.len() == nf
            && self.pw.len() == nw;
        if ok {
            Ok(())
        } else {
            Err(BuildError::Internal("a list index is out of range"))
        }
    }

    /// Distinct fluid–fluid pairs of the candidate lists (i < j, in slot order) and the pair of
    /// every candidate slot (found in the partner's list for j < i).
    fn pair_ff(&mut self) -> Result<(), BuildError> {
        let what = "the neighbour pairs";
        let cand = &self.cand_ff;
        let pairs = &mut self.ff_pairs;
        pairs.a.clear();
        pairs.b.clear();
        // symmetric lists: half the candidates are pairs i < j
        memory::reserve(&mut pairs.a, cand.j.len() / 2, what)?;
        memory::reserve(&mut pairs.b, cand.j.len() / 2, what)?;
        self.ff_src.clear();
        memory::resize(&mut self.ff_src, cand.j.len(), 0, what)?;
        for i in 0..cand.count.len() {
            let a = cand.off[i] as usize;
            for (s, &j) in cand.of(i).iter().enumerate() {
                if j as usize > i {
                    self.ff_src[a + s] = pairs.a.len() as u32;
                    pairs.a.push(i as u32);
                    pairs.b.push(j);
                }
            }
        }
        memory::resize(&mut pairs.val, pairs.a.len(), PairVal::default(), what)?;
        let src = SharedMut(self.ff_src.as_mut_ptr());
        let asymmetric = AtomicBool::new(false);
        (0..cand.count.len())
            .into_par_iter()
            .with_min_len(crate::blocks::grain(cand.count.len(), 128))
            .for_each(|i| {
                let a = cand.off[i] as usize;
                for (s, &j) in cand.of(i).iter().enumerate() {
                    let j = j as usize;
                    if j < i {
                        let Some(k) = find(cand.of(j), i as u32) else {
                            asymmetric.store(true, Ordering::Relaxed);
                            continue;
                        };
                        let t = cand.off[j] as usize + k as usize;
                        // SAFETY: this task writes only the lower slots of particle i and reads
                        // only upper slots (of j < i), which no task writes here.
                        unsafe { src.get().add(a + s).write(src.get().add(t).read()) };
                    }
                }
            });
        if asymmetric.into_inner() {
            return Err(BuildError::Internal(
                "fluid candidate lists are not symmetric",
            ));
        }
        Ok(())
    }

    /// Fluid–wall pairs: one per fw candidate slot; each wf slot maps to the fw slot of the same
    /// pair (the two candidate lists are transposes of each other).
    fn pair_fw(&mut self) -> Result<(), BuildError> {
        let what = "the neighbour pairs";
        let (fw, wf) = (&self.cand_fw, &self.cand_wf);
        pairs_of_lists(&mut self.fw_pairs, fw)?;
        self.fw_src.clear();
        memory::reserve(&mut self.fw_src, fw.j.len(), what)?;
        self.fw_src.extend(0..fw.j.len() as u32);
        self.wf_src.clear();
        memory::resize(&mut self.wf_src, wf.j.len(), 0, what)?;
        let src = SharedMut(self.wf_src.as_mut_ptr());
        let asymmetric = AtomicBool::new(false);
        (0..wf.count.len())
            .into_par_iter()
            .with_min_len(crate::blocks::grain(wf.count.len(), 128))
            .for_each(|k| {
                let a = wf.off[k] as usize;
                for (s, &i) in wf.of(k).iter().enumerate() {
                    let i = i as usize;
                    let Some(slot) = find(fw.of(i), k as u32) else {
                        asymmetric.store(true, Ordering::Relaxed);
                        continue;
                    };
                    // SAFETY: this task writes only the slots of wall k.
                    unsafe { src.get().add(a + s).write(fw.off[i] + slot) };
                }
            });
        if asymmetric.into_inner() {
            return Err(BuildError::Internal(
                "fluid-wall and wall-fluid candidate lists are not transposes",
            ));
        }
        Ok(())
    }

    /// The sums of the last pass over the fluid–fluid pairs of the last build (the prediction's
    /// viscous sum, [`Neighbours::scatter_ff`]), where the pass that computes the fluid
    /// positions of the next build packs them (one [x, z] per particle), and the check of
    /// whether a particle has moved far enough to need new candidates ([`Moves::record`]; then
    /// [`Neighbours::build`] with the result).
    pub fn for_prediction(
        &mut self,
        kernel: &Wendland,
    ) -> (HalfSums<'_, 2>, (&mut [[f64; 2]], Moves<'_>)) {
        let half_skin = 0.5 * SKIN_H * kernel.h;
        let moves = Moves {
            xc: &self.xc,
            zc: &self.zc,
            lim2: half_skin * half_skin,
            stale: self.stale,
        };
        (half::sums(&self.half), (&mut self.pf, moves))
    }

    /// Lists at fluid positions (x, z); walls (wx, wz) are fixed. Candidates are rebuilt only when
    /// a particle has moved more than skin/2 since their build. `packed`: the positions were
    /// packed by [`Moves::record`] already, with `Some(moved)` any of its results; `None`: they
    /// are packed and checked here. `records`: whether the pair records are evaluated here or
    /// by the step's first pass over the pairs.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        packed: Option<bool>,
        x: &[f64],
        z: &[f64],
        wx: &[f64],
        wz: &[f64],
        kernel: &Wendland,
        records: Records,
    ) -> Result<(), BuildError> {
        let moved = packed.unwrap_or_else(|| {
            let (_, (pf, moves)) = self.for_prediction(kernel);
            let moved = AtomicBool::new(false);
            pf.par_iter_mut()
                .zip(x.par_iter().zip(z))
                .enumerate()
                .with_min_len(crate::blocks::min_len(x.len()))
                .for_each(|(i, (p, (&x, &z)))| {
                    if moves.record(i, p, x, z) {
                        moved.store(true, Ordering::Relaxed);
                    }
                });
            moved.into_inner()
        });
        if moved || self.stale {
            self.rebuild_candidates(x, z, wx, wz, kernel)?;
        }
        if let Records::Now { eta2 } = records {
            // both families in one loop, split into the step's thread blocks (`crate::blocks`);
            // the lists are filled by the first pass that reads them (`Neighbours::fused`)
            let positions = (&self.pf[..], &self.pw[..]);
            eval_pairs(
                &mut self.ff_pairs,
                &mut self.fw_pairs,
                positions,
                kernel,
                eta2,
            );
        }
        Ok(())
    }

    /// Fill every list now (after a restore, when no pass of a step follows the build): the
    /// fluid–wall and wall–fluid lists, and the directed fluid–fluid list when it is kept.
    pub fn compact_all(&mut self) {
        let fill = |list: Fused<'_>| {
            let n = list.cand.count.len();
            (0..n)
                .into_par_iter()
                .with_min_len(crate::blocks::min_len(n))
                // SAFETY: each particle is visited once.
                .for_each(|i| unsafe { list.visit(i, |_, _, _, _| {}) });
        };
        fill(fused(
            &mut self.fw,
            &self.cand_fw,
            &self.fw_src,
            &self.fw_pairs,
        ));
        fill(fused(
            &mut self.wf,
            &self.cand_wf,
            &self.wf_src,
            &self.fw_pairs,
        ));
        if self.directed_ff {
            fill(fused(
                &mut self.ff,
                &self.cand_ff,
                &self.ff_src,
                &self.ff_pairs,
            ));
        }
    }

    /// The fluid–wall list, to be filled by the first pass that reads it, beside the sums of the
    /// last pass over the fluid–fluid pairs ([`Neighbours::scatter_ff`]).
    pub fn fw_with_sums<const K: usize>(&mut self) -> (Fused<'_>, HalfSums<'_, K>) {
        (
            fused(&mut self.fw, &self.cand_fw, &self.fw_src, &self.fw_pairs),
            half::sums(&self.half),
        )
    }

    /// The step's fluid–fluid, fluid–wall and wall–fluid lists, to be filled by the first pass
    /// that reads each (after [`Neighbours::build`]); the directed fluid–fluid list must be
    /// kept ([`Neighbours::keep_directed_ff`]).
    pub fn fused(&mut self) -> [Fused<'_>; 3] {
        assert!(
            self.directed_ff,
            "the directed fluid-fluid list is kept (Neighbours::keep_directed_ff)"
        );
        [
            fused(&mut self.ff, &self.cand_ff, &self.ff_src, &self.ff_pairs),
            fused(&mut self.fw, &self.cand_fw, &self.fw_src, &self.fw_pairs),
            fused(&mut self.wf, &self.cand_wf, &self.wf_src, &self.fw_pairs),
        ]
    }
}
