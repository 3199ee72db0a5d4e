//! The live handles this FMU gave the host: instances (`fmi2Component`) and FMU states
//! (`fmi2FMUstate`), each registered by address while it lives.
//!
//! An entry point looks a handle up here before it reads the memory behind it, so a stale
//! pointer (an instance or a state freed already, a state freed twice through a copied pointer)
//! or a foreign one is recognised without touching freed memory: the call returns `fmi2Error`
//! (with a log line when the instance is live) instead of crashing the host. The cookies of the
//! handles are a second check on top.

use crate::FmuState;
use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Mutex, MutexGuard};

/// Addresses of the live instances.
static INSTANCES: Mutex<BTreeSet<usize>> = Mutex::new(BTreeSet::new());
/// Addresses of the live FMU states, each with the instance that made it.
static STATES: Mutex<BTreeMap<usize, usize>> = Mutex::new(BTreeMap::new());

/// A registry, even after a panic elsewhere poisoned its lock (its sets are never left
/// half-updated: each change is one insert or remove).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Cookie of a live [`StateHandle`] ("TLDSTATE").
const STATE_COOKIE: u64 = 0x544c_4453_5441_5445;

/// What an `fmi2FMUstate` points to.
pub struct StateHandle {
    cookie: u64,
    /// The saved state.
    pub state: FmuState,
}

/// Register a new instance.
pub fn add_instance(c: *mut std::ffi::c_void) {
    lock(&INSTANCES).insert(c as usize);
}

/// Whether `c` is a live instance.
pub fn is_instance(c: *mut std::ffi::c_void) -> bool {
    lock(&INSTANCES).contains(&(c as usize))
}

/// Unregister an instance (`None` if it was not live). The states it made are unregistered too
/// and returned, for the caller to free.
pub fn remove_instance(c: *mut std::ffi::c_void) -> Option<Vec<*mut StateHandle>> {
    if !lock(&INSTANCES).remove(&(c as usize)) {
        return None;
    }
    let mut states = lock(&STATES);
    let owned: Vec<usize> = states
        .iter()
        .filter(|(_, &owner)| owner == c as usize)
        .map(|(&s, _)| s)
        .collect();
    for s in &owned {
        states.remove(s);
    }
    Some(owned.into_iter().map(|s| s as *mut StateHandle).collect())
}

/// A new state handle made by instance `owner`, registered.
pub fn new_state(owner: *mut std::ffi::c_void, state: FmuState) -> *mut StateHandle {
    let p = Box::into_raw(Box::new(StateHandle {
        cookie: STATE_COOKIE,
        state,
    }));
    lock(&STATES).insert(p as usize, owner as usize);
    p
}

/// The live state behind `p`, or an error naming why not.
///
/// # Safety
/// The returned reference is valid until the state is freed ([`free_state`]); the host must
/// not free it meanwhile from another thread (FMI 2.0: calls on one instance are sequential).
pub unsafe fn state<'a>(p: *mut std::ffi::c_void) -> Result<&'a mut StateHandle, String> {
    if p.is_null() {
        return Err("NULL FMUstate".into());
    }
    if !lock(&STATES).contains_key(&(p as usize)) {
        return Err(format!(
            "FMUstate {p:?} is not a live state of this FMU (freed already, or not made by it)"
        ));
    }
    // SAFETY: registered, so a live Box<StateHandle> of this module.
    let h = unsafe { &mut *(p as *mut StateHandle) };
    if h.cookie != STATE_COOKIE {
        return Err(format!("FMUstate {p:?} is damaged (bad cookie)"));
    }
    Ok(h)
}

/// Unregister and free the state behind `p`; an error if it is not live.
pub fn free_state(p: *mut std::ffi::c_void) -> Result<(), String> {
    if lock(&STATES).remove(&(p as usize)).is_none() {
        return Err(format!(
            "FMUstate {p:?} is not a live state of this FMU (freed already, or not made by it)"
        ));
    }
    // SAFETY: it was registered, so a live Box<StateHandle>, now unregistered: freed once.
    unsafe { drop_state(p as *mut StateHandle) };
    Ok(())
}

/// Free a state handle already unregistered.
///
/// # Safety
/// `p` from [`new_state`], unregistered, not used afterwards.
pub unsafe fn drop_state(p: *mut StateHandle) {
    // SAFETY: the caller's contract.
    let mut h = unsafe { Box::from_raw(p) };
    h.cookie = 0;
    drop(h);
}
