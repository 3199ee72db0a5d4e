//! Thread blocks of the per-step parallel loops (docs/model.md#neighbour-lists-and-arithmetic), and
//! how many threads a step uses.
//!
//! Every per-particle loop of a step is split into the same contiguous blocks of particle
//! indices, one per thread (rounded up to a power of two), instead of rayon's default adaptive
//! splitting. The step runs on one pool thread, which keeps the first block; the other block is
//! stolen by the second thread. With a fixed split the same thread handles the same particles in
//! every loop of the step, so the neighbour lists a thread writes are the lists it reads next,
//! in its own cache: measured on the 2-core machine, adaptive splitting made the second thread's
//! share of the passes ~40 % slower than the same work on one thread (the lists migrated between
//! cores every loop). Results do not depend on the split: every item is computed independently.
//!
//! # The step's width
//!
//! An explicit step has five or six parallel regions (six with screens or viscosity), so when another
//! process holds the second core each join waits for a descheduled thread, and two threads can be
//! slower than one. The *width* of a step is how many of the pool's threads its loops are split for
//! ([`with_width`]); at width 1 no loop splits, so the step runs on the calling thread alone
//! with no synchronisation, and the pool's other threads sleep. Since no item depends on the split, the width never changes a
//! number, and it may change between any two steps.
//!
//! [`StepThreads`] chooses the width per solver ([`ThreadPolicy::Auto`], the default): it times
//! short alternating runs of steps at the pool's width and at width 1 (twice as many before
//! it drops threads) and keeps one thread when the pool's threads do not pay, trying again
//! from time to time (the load of a shared machine changes); a choice of the pool's threads
//! is checked while it runs, on the mean step of every 256 steps against the trial's
//! one-thread mean, the first block deciding whether the choice holds and a later one
//! starting a new trial ([`Sustained`]).
//! `TLD_STEP_THREADS=all` (or [`ThreadPolicy::All`]) keeps every thread of the pool, as without
//! the choice; `RAYON_NUM_THREADS=1` makes the pool itself one thread.

use std::cell::Cell;
use std::time::Instant;

thread_local! {
    /// Width of the step running on this thread (0: the pool's thread count).
    static WIDTH: Cell<usize> = const { Cell::new(0) };
}

/// Threads the loops started from this thread are split for: the step's width, at most the
/// pool's thread count.
pub(crate) fn width() -> usize {
    let pool = rayon::current_num_threads();
    match WIDTH.with(Cell::get) {
        0 => pool,
        w => w.min(pool),
    }
}

/// Run `f` with the loops it starts from this thread split for `threads` threads (0: the pool's
/// count), restoring the previous width afterwards (also on unwinding).
pub(crate) fn with_width<R>(threads: usize, f: impl FnOnce() -> R) -> R {
    struct Restore(usize);
    impl Drop for Restore {
        fn drop(&mut self) {
            WIDTH.with(|w| w.set(self.0));
        }
    }
    let _restore = Restore(WIDTH.with(|w| w.replace(threads)));
    f()
}

/// Particles per chunk of the loops that sum over the fluid (fixed, so that the chunk sums,
/// combined in chunk order, are the same for any thread count).
pub(crate) const CHUNK: usize = 256;

/// `a` and `b` together: in one parallel region (`rayon::join`, each free to split its own
/// loops, a thread done with one taking work of the other) when the step is split, one after
/// the other on this thread when it runs on one thread.
pub(crate) fn join<A, B, RA, RB>(a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    B: FnOnce() -> RB + Send,
    RA: Send,
    RB: Send,
{
    if width() == 1 {
        (a(), b())
    } else {
        rayon::join(a, b)
    }
}

/// Minimum items per rayon task (`with_min_len`) so that a loop over `n` items splits into
/// exactly one contiguous block per thread of the step's width (rounded up to a power of two);
/// at width 1 the loop does not split.
pub(crate) fn min_len(n: usize) -> usize {
    let blocks = width().next_power_of_two();
    (n / blocks).max(1)
}

/// Minimum items per task of a loop whose tasks are `grain` items at any width above 1 (loops
/// with uneven items, split finely for balance); at width 1 the loop does not split.
pub(crate) fn grain(n: usize, grain: usize) -> usize {
    if width() == 1 {
        n.max(1)
    } else {
        grain
    }
}

/// Which threads of the pool a solver's steps use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ThreadPolicy {
    /// Measure the pool's threads against one from time to time and use whichever is faster
    /// (the default; `TLD_STEP_THREADS=auto`).
    #[default]
    Auto,
    /// Every thread of the pool, always (`TLD_STEP_THREADS=all`).
    All,
    /// One thread: the steps run on the calling thread alone.
    One,
}

impl ThreadPolicy {
    /// The policy named by `TLD_STEP_THREADS` (`auto`, `all` or `one`; unset or empty: `auto`),
    /// or an error naming the variable and the value.
    pub fn from_env() -> Result<ThreadPolicy, String> {
        match std::env::var("TLD_STEP_THREADS") {
            Err(_) => Ok(ThreadPolicy::Auto),
            Ok(v) => match v.trim() {
                "" | "auto" => Ok(ThreadPolicy::Auto),
                "all" => Ok(ThreadPolicy::All),
                "one" | "1" => Ok(ThreadPolicy::One),
                other => Err(format!(
                    "TLD_STEP_THREADS = '{other}' is not auto, all or one; using auto"
                )),
            },
        }
    }
}

/// Steps per timed run of a trial.
const TRIAL_RUN: u32 = 16;
/// Pairs of runs (pool width, width 1) per trial; when their median says one thread, as many
/// again are timed and the median of all decides (a single noisy trial does not drop threads).
const TRIAL_PAIRS: usize = 6;
/// The pool's threads are kept when they take at most this fraction of one thread's time.
const PAYS: f64 = 0.95;
/// Steps between the end of a trial and the next one; doubled while the choice stays the same,
/// up to [`MAX_INTERVAL`].
const FIRST_INTERVAL: u64 = 2_000;
const MAX_INTERVAL: u64 = 64_000;
/// Steps per block of the sustained check of a choice of the pool's threads ([`Sustained`]).
const CHECK_RUN: u32 = 256;
/// The pool's threads are dropped when a check block's mean step takes more than this fraction
/// of the trial's one-thread mean (above [`PAYS`], so that a choice near the edge does not flap).
const HOLDS: f64 = 1.0;

/// The running check of a choice of the pool's threads: the mean step over blocks of
/// [`CHECK_RUN`] steps against the one-thread mean step of the trial that chose them.
///
/// The trial compares medians of short runs, which a descheduled thread's stalls do not move;
/// on a machine whose other core is busy those stalls are what the pool's threads cost (measured
/// with a spinning process on one core of the 2-core VM: the trial's median ratio 0.8 in some
/// runs, while runs of 257–514 steps at two threads had a mean step 1.03–1.86 times that of one
/// thread, docs/performance.md#threads-the-automatic-choice).
///
/// The first block, right after its trial, decides: over the trial's mean, one thread is chosen.
/// A later block over it starts a new trial instead, since a shared machine's speed drifts
/// (measured: one-thread runs 1.2–1.8 wall-s per simulated s within a quarter hour) and a block
/// that is only slower than an old one-thread mean says nothing about one thread now.
#[derive(Clone, Debug)]
struct Sustained {
    /// Mean step of the trial's one-thread runs (s).
    narrow: f64,
    /// The block so far: its summed step times and steps.
    sum: f64,
    steps: u32,
    /// No block has been measured since the trial (the choice is not final yet).
    first: bool,
}

/// Where a solver's thread choice stands.
#[derive(Clone, Debug)]
enum Phase {
    /// Timing run `run` of the current trial (pairs of a run at the pool's width and one at
    /// width 1, in the order AB BA AB …), its `done` timed steps so far, `warm` once its
    /// first (untimed) step is taken; `pairs` pairs in all ([`TRIAL_PAIRS`], or twice that
    /// once the first ones said one thread).
    Trial {
        run: usize,
        done: u32,
        warm: bool,
        pairs: usize,
        wide: [f64; 2 * TRIAL_PAIRS],
        narrow: [f64; 2 * TRIAL_PAIRS],
    },
    /// Stepping at `width` for `left` more steps before the next trial, the pool's threads
    /// under their sustained check.
    Chosen {
        width: usize,
        left: u64,
        check: Option<Sustained>,
    },
}

impl Phase {
    fn trial() -> Phase {
        Phase::Trial {
            run: 0,
            done: 0,
            warm: false,
            pairs: TRIAL_PAIRS,
            wide: [0.0; 2 * TRIAL_PAIRS],
            narrow: [0.0; 2 * TRIAL_PAIRS],
        }
    }
}

/// The thread choice of one solver (see the module docs); not part of its state: it changes
/// timing only, never a number.
#[derive(Clone, Debug)]
pub(crate) struct StepThreads {
    policy: ThreadPolicy,
    phase: Phase,
    /// Width of the last choice (0: none yet) and the steps until the next trial after it.
    chosen: usize,
    interval: u64,
    /// Width of the last step.
    last: usize,
    /// A message for the host's log (a new choice, or a bad `TLD_STEP_THREADS`).
    note: Option<String>,
}

impl StepThreads {
    /// The choice of `TLD_STEP_THREADS` (a bad value is noted and taken as `auto`).
    pub fn from_env() -> StepThreads {
        let (policy, note) = match ThreadPolicy::from_env() {
            Ok(p) => (p, None),
            Err(e) => (ThreadPolicy::Auto, Some(e)),
        };
        let mut s = StepThreads::new(policy);
        s.note = note;
        s
    }

    /// A choice under `policy`, starting with a trial.
    pub fn new(policy: ThreadPolicy) -> StepThreads {
        StepThreads {
            policy,
            phase: Phase::trial(),
            chosen: 0,
            interval: FIRST_INTERVAL,
            last: 0,
            note: None,
        }
    }

    /// Set the policy (a new trial starts under `Auto`).
    pub fn set_policy(&mut self, policy: ThreadPolicy) {
        let note = self.note.take();
        *self = StepThreads::new(policy);
        self.note = note;
    }

    /// The policy.
    pub fn policy(&self) -> ThreadPolicy {
        self.policy
    }

    /// Width of the last step (0 before the first).
    pub fn last_width(&self) -> usize {
        self.last
    }

    /// The pending message for the host's log, if any.
    pub fn take_note(&mut self) -> Option<String> {
        self.note.take()
    }

    /// Run one step `f` at the width the policy gives now, timing it when a trial needs it.
    pub fn step<R>(&mut self, f: impl FnOnce() -> R) -> R {
        let pool = rayon::current_num_threads();
        let width = match self.policy {
            ThreadPolicy::All => pool,
            ThreadPolicy::One => 1,
            ThreadPolicy::Auto if pool == 1 => 1,
            ThreadPolicy::Auto => match &self.phase {
                // AB BA AB …: wide narrow, narrow wide, …, so a drifting machine speed cancels
                Phase::Trial { run, .. } => {
                    if (run % 2 == 0) != ((run / 2) % 2 == 1) {
                        pool
                    } else {
                        1
                    }
                }
                Phase::Chosen { width, .. } => (*width).min(pool),
            },
        };
        self.last = width;
        if self.policy != ThreadPolicy::Auto || pool == 1 {
            return with_width(width, f);
        }
        let t0 = Instant::now();
        let r = with_width(width, f);
        let elapsed = t0.elapsed().as_secs_f64();
        self.account(width == pool, pool, elapsed);
        r
    }

    /// Book one step of `elapsed` seconds (at the pool's width if `wide`).
    fn account(&mut self, wide: bool, pool: usize, elapsed: f64) {
        match &mut self.phase {
            Phase::Chosen { left, check, .. } => {
                *left = left.saturating_sub(1);
                // only a choice of the pool's threads has a check: every step here is wide
                if let Some(c) = check.as_mut() {
                    c.sum += elapsed;
                    c.steps += 1;
                    if c.steps == CHECK_RUN {
                        let mean = c.sum / f64::from(CHECK_RUN);
                        let (narrow, first) = (c.narrow, c.first);
                        (c.sum, c.steps, c.first) = (0.0, 0, false);
                        match (mean > HOLDS * narrow, first) {
                            // the block right after the trial overturns it
                            (true, true) => {
                                self.choose(1, pool, || {
                                    format!(
                                        "{pool} threads took {:.0} us per step over {CHECK_RUN} \
                                         steps against {:.0} us on 1 in the trial",
                                        1e6 * mean,
                                        1e6 * narrow
                                    )
                                });
                                return;
                            }
                            // a later block: the trial's one-thread mean may be stale (a shared
                            // machine's speed drifts), so both widths are timed again and the
                            // new trial's first block decides against its own mean
                            (true, false) => {
                                self.phase = Phase::trial();
                                return;
                            }
                            (false, true) => {
                                self.choose(pool, pool, || {
                                    format!(
                                        "{pool} threads took {:.2} times the wall time of 1 per \
                                         step ({:.0} us over {CHECK_RUN} steps against {:.0} us)",
                                        mean / narrow,
                                        1e6 * mean,
                                        1e6 * narrow
                                    )
                                });
                                return;
                            }
                            (false, false) => {}
                        }
                    }
                }
                if *left == 0 {
                    self.phase = Phase::trial();
                }
            }
            Phase::Trial {
                run,
                done,
                warm,
                pairs,
                wide: tw,
                narrow: tn,
            } => {
                // the first step of a run is not timed: it pays for switching (the other
                // thread waking up, or the caches of the other core's block)
                if !*warm {
                    *warm = true;
                    return;
                }
                *done += 1;
                let slot = *run / 2;
                if wide {
                    tw[slot] += elapsed;
                } else {
                    tn[slot] += elapsed;
                }
                if *done < TRIAL_RUN {
                    return;
                }
                *done = 0;
                *warm = false;
                *run += 1;
                let p = *pairs;
                if *run < 2 * p {
                    return;
                }
                let mut ratios = [0.0; 2 * TRIAL_PAIRS];
                for (r, (w, n)) in ratios.iter_mut().zip(tw.iter().zip(tn.iter())).take(p) {
                    *r = w / n;
                }
                let ratios = &mut ratios[..p];
                ratios.sort_unstable_by(f64::total_cmp);
                let ratio = 0.5 * (ratios[p / 2 - 1] + ratios[p / 2]);
                if ratio > PAYS && p == TRIAL_PAIRS {
                    // one thread, from a single trial: as many pairs again before deciding
                    *pairs = 2 * TRIAL_PAIRS;
                    return;
                }
                let steps = (p as u32 * TRIAL_RUN) as f64;
                let (w, n): (f64, f64) = (tw[..p].iter().sum(), tn[..p].iter().sum());
                if ratio <= PAYS {
                    // provisional until the first sustained block confirms it
                    self.phase = Phase::Chosen {
                        width: pool,
                        left: u64::MAX,
                        check: Some(Sustained {
                            narrow: n / steps,
                            sum: 0.0,
                            steps: 0,
                            first: true,
                        }),
                    };
                } else {
                    self.choose(1, pool, || {
                        format!(
                            "{pool} threads took {ratio:.2} times the wall time of 1 per step \
                             (median of {p} alternating pairs of {TRIAL_RUN} steps; {:.0} vs \
                             {:.0} us per step)",
                            1e6 * w / steps,
                            1e6 * n / steps,
                        )
                    });
                }
            }
        }
    }

    /// Make `width` the choice for the next interval (doubled when the choice stays the same),
    /// noting `reason` for the host's log when the choice changes (formatted only then).
    fn choose(&mut self, width: usize, pool: usize, reason: impl FnOnce() -> String) {
        if width == self.chosen {
            self.interval = (2 * self.interval).min(MAX_INTERVAL);
        } else {
            self.interval = FIRST_INTERVAL;
            self.note = Some(format!(
                "threads: {}: stepping with {width} thread{} (measured again in {} steps; \
                 TLD_STEP_THREADS=all keeps every thread, RAYON_NUM_THREADS=1 makes one)",
                reason(),
                if width == 1 { "" } else { "s" },
                self.interval
            ));
            self.chosen = width;
        }
        let check = match &self.phase {
            Phase::Chosen { check: Some(c), .. } if width == pool => Some(c.clone()),
            _ => None,
        };
        self.phase = Phase::Chosen {
            width,
            left: self.interval,
            check,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feed a trial with steps of `wide` s at the pool's width and `narrow` s at width 1, in
    /// the order the trial asks for them, until it decides (after the steps of the current
    /// choice, if one is in force), then its sustained check with steps of `sustained` s at
    /// the pool's width.
    fn decide_sustained(
        t: &mut StepThreads,
        pool: usize,
        wide: f64,
        narrow: f64,
        sustained: f64,
    ) -> usize {
        while let Phase::Chosen { width, .. } = t.phase {
            let is_wide = width == pool;
            t.account(is_wide, pool, if is_wide { wide } else { narrow });
        }
        for _ in 0..4 * TRIAL_PAIRS * (TRIAL_RUN as usize + 1) {
            let Phase::Trial { run, .. } = t.phase else {
                break;
            };
            let is_wide = (run % 2 == 0) != ((run / 2) % 2 == 1);
            t.account(is_wide, pool, if is_wide { wide } else { narrow });
        }
        for _ in 0..CHECK_RUN {
            match &t.phase {
                Phase::Chosen {
                    width,
                    check: Some(c),
                    ..
                } if *width == pool && c.first => t.account(true, pool, sustained),
                _ => break,
            }
        }
        match &t.phase {
            Phase::Chosen { width, check, .. } => {
                assert!(check.as_ref().is_none_or(|c| !c.first), "not final");
                *width
            }
            Phase::Trial { .. } => panic!("no decision after a whole trial"),
        }
    }

    /// [`decide_sustained`] with the pool's threads as fast in sustained stepping as in the
    /// trial.
    fn decide(t: &mut StepThreads, pool: usize, wide: f64, narrow: f64) -> usize {
        decide_sustained(t, pool, wide, narrow, wide)
    }

    #[test]
    fn two_threads_are_kept_only_when_they_pay() {
        let mut t = StepThreads::new(ThreadPolicy::Auto);
        assert_eq!(decide(&mut t, 2, 0.6e-3, 1.0e-3), 2);
        let note = t.take_note().expect("the first choice is logged");
        assert!(note.contains("stepping with 2 threads"), "{note}");
        assert!(note.contains("TLD_STEP_THREADS=all"), "{note}");
        // the same choice again: not logged, and the next trial comes later
        let Phase::Chosen { left, .. } = t.phase else {
            unreachable!()
        };
        assert_eq!(left, FIRST_INTERVAL);
        for _ in 0..left {
            t.account(true, 2, 0.6e-3);
        }
        assert!(
            matches!(t.phase, Phase::Trial { .. }),
            "a new trial after the interval"
        );
        assert_eq!(decide(&mut t, 2, 0.6e-3, 1.0e-3), 2);
        assert_eq!(t.take_note(), None);
        assert_eq!(t.interval, 2 * FIRST_INTERVAL);
        // the machine gets crowded: two threads no longer pay (within 5 %), one is chosen
        assert_eq!(decide(&mut t, 2, 0.97e-3, 1.0e-3), 1);
        let note = t.take_note().expect("a new choice is logged");
        assert!(note.contains("stepping with 1 thread "), "{note}");
        assert_eq!(t.interval, FIRST_INTERVAL);
    }

    #[test]
    fn stalls_the_trial_does_not_see_drop_the_pools_threads() {
        // the trial's medians favour two threads; their sustained mean step is 1.3 times one
        // thread's: one thread is chosen and logged, and the interval grows while it stays so
        let mut t = StepThreads::new(ThreadPolicy::Auto);
        assert_eq!(decide_sustained(&mut t, 2, 0.6e-3, 1.0e-3, 1.3e-3), 1);
        let note = t.take_note().expect("the choice is logged");
        assert!(note.contains("over 256 steps"), "{note}");
        assert!(note.contains("stepping with 1 thread "), "{note}");
        assert_eq!(t.interval, FIRST_INTERVAL);
        assert_eq!(decide_sustained(&mut t, 2, 0.6e-3, 1.0e-3, 1.3e-3), 1);
        assert_eq!(t.take_note(), None);
        assert_eq!(t.interval, 2 * FIRST_INTERVAL);
    }

    /// A choice of two threads (0.6 ms a step against 1 ms on one), its note taken.
    fn two_threads_chosen() -> StepThreads {
        let mut t = StepThreads::new(ThreadPolicy::Auto);
        assert_eq!(decide(&mut t, 2, 0.6e-3, 1.0e-3), 2);
        t.take_note();
        t
    }

    /// Steps of `wide` s at the pool's width from a choice of two threads mid-interval until
    /// the sustained check starts a new trial (panics if none within two blocks).
    fn crowd_until_a_trial(t: &mut StepThreads, wide: f64) {
        for _ in 0..100 {
            t.account(true, 2, 0.6e-3);
        }
        for _ in 0..2 * CHECK_RUN {
            if let Phase::Trial { .. } = t.phase {
                return;
            }
            t.account(true, 2, wide);
        }
        panic!("no new trial after a block over the trial's one-thread mean");
    }

    #[test]
    fn a_crowded_block_later_drops_the_pools_threads() {
        let mut t = two_threads_chosen();
        // another process takes the second core in the middle of the interval: a new trial,
        // which sees it (two threads 1.5 times slower than one), and one thread is chosen
        crowd_until_a_trial(&mut t, 1.5e-3);
        assert_eq!(t.take_note(), None, "a new trial is not a new choice");
        assert_eq!(decide(&mut t, 2, 1.5e-3, 1.0e-3), 1);
        let Phase::Chosen { width, left, .. } = t.phase else {
            unreachable!()
        };
        assert_eq!((width, left), (1, FIRST_INTERVAL));
        assert!(t.take_note().unwrap().contains("stepping with 1 thread "));
        // stalls that the new trial's medians miss: its first block drops the threads
        let mut t = two_threads_chosen();
        crowd_until_a_trial(&mut t, 1.5e-3);
        assert_eq!(decide_sustained(&mut t, 2, 0.6e-3, 1.0e-3, 1.5e-3), 1);
        assert!(t.take_note().unwrap().contains("over 256 steps"));
    }

    #[test]
    fn a_machine_that_slows_down_keeps_the_pools_threads() {
        // the whole machine runs at half speed later: two threads' blocks exceed the old
        // one-thread mean, the new trial times both widths again, and two threads still pay
        let mut t = two_threads_chosen();
        crowd_until_a_trial(&mut t, 1.2e-3);
        assert_eq!(decide_sustained(&mut t, 2, 1.2e-3, 2.0e-3, 1.2e-3), 2);
        assert_eq!(t.take_note(), None, "the choice did not change");
        let Phase::Chosen { check, .. } = &t.phase else {
            unreachable!()
        };
        assert!(
            check
                .as_ref()
                .is_some_and(|c| (c.narrow - 2.0e-3).abs() < 1e-12),
            "the new baseline"
        );
    }

    #[test]
    fn a_few_disturbed_runs_do_not_decide() {
        // two of the six pairs have a wide run 5 times slower (a descheduled thread): the
        // median of the pair ratios still sees two threads paying
        let mut t = StepThreads::new(ThreadPolicy::Auto);
        let mut k = 0;
        while let Phase::Trial { run, .. } = t.phase {
            let is_wide = (run % 2 == 0) != ((run / 2) % 2 == 1);
            let slow = is_wide && run / 2 < 2;
            t.account(
                is_wide,
                2,
                if !is_wide {
                    1e-3
                } else if slow {
                    3e-3
                } else {
                    0.6e-3
                },
            );
            k += 1;
            assert!(k < 1000);
        }
        assert!(matches!(t.phase, Phase::Chosen { width: 2, .. }));
    }

    #[test]
    fn one_noisy_trial_does_not_drop_the_pools_threads() {
        // the first six pairs mostly see two threads slower (a tenant's burst): six more are
        // timed, which see them paying, and the median of all twelve keeps them
        let feed = |t: &mut StepThreads, slow_pairs: usize| {
            let mut k = 0;
            while let Phase::Trial { run, .. } = t.phase {
                let is_wide = (run % 2 == 0) != ((run / 2) % 2 == 1);
                let wide = if run / 2 < slow_pairs { 1.2e-3 } else { 0.6e-3 };
                t.account(is_wide, 2, if is_wide { wide } else { 1e-3 });
                k += 1;
                assert!(k < 1000);
            }
            k
        };
        let mut t = StepThreads::new(ThreadPolicy::Auto);
        let steps = feed(&mut t, 4);
        assert!(matches!(t.phase, Phase::Chosen { width: 2, .. }));
        assert_eq!(
            steps,
            4 * TRIAL_PAIRS * (TRIAL_RUN as usize + 1),
            "twelve pairs timed"
        );
        // a machine where two threads never pay: one thread, after twelve pairs
        let mut t = StepThreads::new(ThreadPolicy::Auto);
        feed(&mut t, 2 * TRIAL_PAIRS);
        assert!(matches!(t.phase, Phase::Chosen { width: 1, .. }));
        assert!(t
            .take_note()
            .unwrap()
            .contains("median of 12 alternating pairs"));
        // a first trial that says two threads pay decides at once
        let mut t = StepThreads::new(ThreadPolicy::Auto);
        assert_eq!(feed(&mut t, 0), 2 * TRIAL_PAIRS * (TRIAL_RUN as usize + 1));
    }

    #[test]
    fn width_scopes_nest_and_bound_the_loops() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        pool.install(|| {
            assert_eq!(width(), 2);
            assert_eq!(min_len(1000), 500);
            with_width(1, || {
                assert_eq!(min_len(1000), 1000);
                assert_eq!(grain(1000, 64), 1000);
                with_width(0, || assert_eq!(grain(1000, 64), 64));
                assert_eq!(width(), 1);
            });
            assert_eq!(width(), 2);
            // a width above the pool's is the pool's
            with_width(8, || assert_eq!(width(), 2));
        });
    }
}
