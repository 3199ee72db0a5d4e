//! Fallible allocation of the solver's per-particle arrays: an allocation the system refuses is
//! an error naming what it was for and its size, never an abort of the process (a host that
//! loads the FMU must survive a scene too large for its memory).

use std::fmt;

/// Solver memory per fluid particle (bytes), measured (test `memory_per_particle` of
/// `solver/tests/resources.rs`), for the resource bounds' messages.
pub const BYTES_PER_FLUID: usize = 2400;

/// Solver memory per wall particle (bytes), measured like [`BYTES_PER_FLUID`].
pub const BYTES_PER_WALL: usize = 400;

/// An allocation the system refused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutOfMemory {
    /// What the memory was for.
    pub what: &'static str,
    /// Bytes asked for.
    pub bytes: usize,
}

impl fmt::Display for OutOfMemory {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "out of memory: cannot allocate {:.1} MB for {}",
            self.bytes as f64 / 1e6,
            self.what
        )
    }
}

impl std::error::Error for OutOfMemory {}

impl From<OutOfMemory> for String {
    fn from(e: OutOfMemory) -> String {
        e.to_string()
    }
}

/// Make room for `extra` more elements in `v`: exactly at its first allocation; when a vector
/// that already has memory has to grow (a neighbour list whose liquid moved into more pairs),
/// with an eighth of headroom, so that a list that grows by a few pairs now and then is not
/// reallocated at every rebuild (a co-simulation step allocates nothing once the lists have
/// their working size; test `a_master_step_allocates_nothing_once_warm` of
/// `fmu/tests/allocations.rs`).
pub(crate) fn reserve<T>(
    v: &mut Vec<T>,
    extra: usize,
    what: &'static str,
) -> Result<(), OutOfMemory> {
    if v.capacity() - v.len() >= extra {
        return Ok(());
    }
    if v.capacity() > 0 {
        let headroom = (v.len() + extra) / 8;
        if v.try_reserve_exact(extra + headroom).is_ok() {
            return Ok(());
        }
    }
    v.try_reserve_exact(extra).map_err(|_| OutOfMemory {
        what,
        bytes: extra.saturating_mul(std::mem::size_of::<T>()),
    })
}

/// Make room for `extra` more elements in `v`, growing its capacity geometrically (for
/// vectors that grow element by element).
#[inline]
pub(crate) fn grow<T>(v: &mut Vec<T>, extra: usize, what: &'static str) -> Result<(), OutOfMemory> {
    if v.capacity() - v.len() >= extra {
        return Ok(());
    }
    v.try_reserve(extra).map_err(|_| OutOfMemory {
        what,
        bytes: extra.saturating_mul(std::mem::size_of::<T>()),
    })
}

/// Resize `v` to `n` elements, new ones `value`.
pub(crate) fn resize<T: Clone>(
    v: &mut Vec<T>,
    n: usize,
    value: T,
    what: &'static str,
) -> Result<(), OutOfMemory> {
    if n > v.len() {
        reserve(v, n - v.len(), what)?;
    }
    v.resize(n, value);
    Ok(())
}

/// A vector of `n` copies of `value`.
pub(crate) fn filled<T: Clone>(
    n: usize,
    value: T,
    what: &'static str,
) -> Result<Vec<T>, OutOfMemory> {
    let mut v = Vec::new();
    resize(&mut v, n, value, what)?;
    Ok(v)
}

/// An empty vector with room for `n` elements.
pub(crate) fn with_capacity<T>(n: usize, what: &'static str) -> Result<Vec<T>, OutOfMemory> {
    let mut v = Vec::new();
    reserve(&mut v, n, what)?;
    Ok(v)
}

/// Collect an iterator of known length into a new vector.
pub(crate) fn collect<T>(
    it: impl ExactSizeIterator<Item = T>,
    what: &'static str,
) -> Result<Vec<T>, OutOfMemory> {
    let mut v = Vec::new();
    reserve(&mut v, it.len(), what)?;
    v.extend(it);
    Ok(v)
}

/// A copy of a slice.
pub(crate) fn copy<T: Clone>(s: &[T], what: &'static str) -> Result<Vec<T>, OutOfMemory> {
    collect(s.iter().cloned(), what)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refused_allocation_is_an_error() {
        let e = filled(usize::MAX / 16, 0.0f64, "a test").unwrap_err();
        assert_eq!(e.what, "a test");
        assert!(e.to_string().contains("out of memory"), "{e}");
        let mut v = vec![1u8; 3];
        assert!(reserve(&mut v, usize::MAX, "a test").is_err());
        assert_eq!(v, [1, 1, 1]);
        assert_eq!(filled(4, 7u32, "x").unwrap(), [7; 4]);
    }
}
