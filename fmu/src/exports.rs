//! The 34 FMI 2.0 co-simulation entry points (`fmi2Functions.h`), a thin layer over
//! [`crate::Component`] (the interface: docs/fmu.md).
//!
//! Every entry point that takes an instance names its [`Function`]: the mode table
//! ([`crate::shell::modes`]) is checked before the call reaches the instance. Every entry point
//! runs inside `catch_unwind`: a panic becomes `fmi2Fatal` with a log line and
//! the instance is marked fatal; it never unwinds into the host, and the panic message goes to
//! the instance's logger only (the panic hook stays silent inside the FMU, see
//! [`install_panic_hook`]). Instance and state pointers are looked up in the registries of live
//! handles ([`crate::handles`]) before they are read; other pointer arguments are checked for
//! NULL; an `Err` from the instance becomes `fmi2Error` and a `logStatusError` line naming the
//! function.

#![allow(non_snake_case)]

use crate::ffi::*;
use crate::handles;
use crate::model_description::guid;
use crate::shell::logging::Category;
use crate::shell::modes::Function;
use crate::Component;
use std::cell::Cell;
use std::ffi::CStr;
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, Once};

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

thread_local! {
    /// Depth of FMI entry points on this thread (the hook is silent while it is > 0).
    static IN_FMI: Cell<u32> = const { Cell::new(0) };
}

/// Where the last panic inside the FMU happened (`file:line:column`), for the log line.
static LAST_PANIC_AT: Mutex<Option<String>> = Mutex::new(None);

/// Whether a panic on this thread happens inside the FMU: inside an FMI entry point, or on a
/// thread of the FMU's pools (`crate::pool`, named `tld-fmu-…`), which run only FMI calls.
fn inside_fmu() -> bool {
    IN_FMI.try_with(|d| d.get() > 0).unwrap_or(false)
        || std::thread::current()
            .name()
            .is_some_and(|n| n.starts_with("tld-fmu"))
}

/// Install (once per process) a panic hook that is silent inside the FMU — the entry point
/// catches the panic and logs it through the instance's logger, so nothing reaches the host's
/// stderr — and otherwise calls the hook that was installed before (a Rust host or test binary
/// keeps its own panic output).
pub fn install_panic_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if inside_fmu() {
                if let Some(l) = info.location() {
                    *LAST_PANIC_AT.lock().unwrap_or_else(|e| e.into_inner()) = Some(l.to_string());
                }
            } else {
                previous(info);
            }
        }));
    });
}

/// Marks the current thread as inside an FMI entry point while it lives.
struct InFmi;

impl InFmi {
    fn enter() -> InFmi {
        install_panic_hook();
        let _ = IN_FMI.try_with(|d| d.set(d.get() + 1));
        InFmi
    }
}

impl Drop for InFmi {
    fn drop(&mut self) {
        let _ = IN_FMI.try_with(|d| d.set(d.get().saturating_sub(1)));
    }
}

/// The panic message with its location, if the hook recorded one.
fn panic_report(p: &(dyn std::any::Any + Send)) -> String {
    let at = LAST_PANIC_AT
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .take();
    match at {
        Some(at) => format!("{} (at {at})", panic_text(p)),
        None => panic_text(p),
    }
}

/// Run `f` on the instance behind `c` as the entry point `function`, translating errors and
/// panics (see module docs). A pointer that is not a live instance gives fmi2Error without being
/// read; a call the mode table does not allow in the instance's mode gives fmi2Error (fmi2Fatal
/// once fatal) with a log line, without running `f` ([`Component::permit`]).
pub(crate) fn with_instance(
    c: Fmi2Component,
    function: Function,
    f: impl FnOnce(&mut Component) -> Result<Fmi2Status, String>,
) -> Fmi2Status {
    if c.is_null() || !handles::is_instance(c) {
        return FMI2_ERROR;
    }
    let _inside = InFmi::enter();
    let inst = c as *mut Component;
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `c` is a live instance (registered by fmi2Instantiate, not yet freed).
        let i = unsafe { &mut *inst };
        if !i.is_live() {
            return FMI2_ERROR;
        }
        if let Err(status) = i.permit(function) {
            return status;
        }
        match f(i) {
            Ok(s) => s,
            Err(msg) => i.error(function, &msg),
        }
    }));
    match r {
        Ok(s) => s,
        Err(p) => {
            let msg = panic_report(p.as_ref());
            let _ = catch_unwind(AssertUnwindSafe(|| {
                // SAFETY: as above; the instance memory is still valid after the unwind.
                let i = unsafe { &mut *inst };
                i.fatal(function, &format!("internal error (panic): {msg}"));
            }));
            FMI2_FATAL
        }
    }
}

/// Log that `function` cannot report what was asked and return fmi2Discard (FMI 2.0 §2.1.3,
/// §4.2.3: "fmi2Discard is returned also if the slave is not able to return the required status
/// information"); the message follows the logging settings like a warning.
fn discard(i: &Component, function: Function, msg: &str) -> Result<Fmi2Status, String> {
    i.log().log(
        FMI2_DISCARD,
        Category::Warning,
        &format!("{}: {msg}", function.name()),
    );
    Ok(FMI2_DISCARD)
}

/// Read a C string argument (NULL → None, invalid UTF-8 → error).
///
/// # Safety
/// `p` must be NULL or point to a NUL-terminated string.
unsafe fn c_str<'a>(p: Fmi2String) -> Result<Option<&'a str>, String> {
    if p.is_null() {
        return Ok(None);
    }
    // SAFETY: caller guarantees a NUL-terminated string.
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map(Some)
        .map_err(|_| "string argument is not valid UTF-8".to_string())
}

/// Build a slice from a C array, allowing NULL when the length is 0.
///
/// # Safety
/// `p` must point to `n` valid elements when `n > 0`.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Result<&'a [T], String> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err("NULL array argument".into())
    } else {
        // SAFETY: caller guarantees `n` elements.
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// Mutable variant of [`slice`].
///
/// # Safety
/// `p` must point to `n` writable elements when `n > 0`.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Result<&'a mut [T], String> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err("NULL array argument".into())
    } else {
        // SAFETY: caller guarantees `n` elements.
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

fn ok(_: ()) -> Fmi2Status {
    FMI2_OK
}

/// fmi2GetTypesPlatform: "default".
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// fmi2GetVersion: "2.0".
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// fmi2SetDebugLogging: no categories switch every category; loggingOn with categories enables
/// only those, off with categories switches those off (`Logger::set_debug_logging`; unknown
/// names → fmi2Error).
///
/// # Safety
/// Host contract of FMI 2.0: `c` from fmi2Instantiate, `categories` holds `n` strings.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const Fmi2String,
) -> Fmi2Status {
    with_instance(c, Function::SetDebugLogging, |i| {
        // SAFETY: host contract.
        let cats = unsafe { slice(categories, n) }?;
        let mut names = Vec::with_capacity(n);
        for &p in cats {
            // SAFETY: host contract.
            names.push(
                unsafe { c_str(p) }?
                    .ok_or("NULL category name")?
                    .to_string(),
            );
        }
        i.set_debug_logging(logging_on != 0, &names).map(ok)
    })
}

/// fmi2Instantiate: co-simulation only; the GUID must match this build's (NULL otherwise, with a
/// log line through the given logger).
///
/// # Safety
/// Host contract of FMI 2.0: valid strings (or NULL) and a valid callback struct (or NULL).
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: Fmi2Type,
    fmu_guid: Fmi2String,
    fmu_resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let _inside = InFmi::enter();
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: host contract (NULL allowed).
        let callbacks = unsafe { functions.as_ref() }.copied();
        // SAFETY: host contract.
        let name = unsafe { c_str(instance_name) }
            .ok()
            .flatten()
            .unwrap_or("")
            .to_string();
        // SAFETY: host contract.
        let resources = unsafe { c_str(fmu_resource_location) }
            .ok()
            .flatten()
            .map(str::to_string);
        let inst = Component::new(&name, resources.as_deref(), callbacks, logging_on != 0);
        // SAFETY: host contract.
        let given = unsafe { c_str(fmu_guid) };
        let problem = if fmu_type != FMI2_CO_SIMULATION {
            Some(format!(
                "fmuType {fmu_type}: this FMU supports co-simulation (fmi2CoSimulation = 1) only"
            ))
        } else {
            match given {
                Ok(Some(g)) if g == guid() => None,
                Ok(Some(g)) => Some(format!(
                    "GUID {g} does not match this FMU's {}: modelDescription.xml and binary differ",
                    guid()
                )),
                _ => Some("no valid GUID given".to_string()),
            }
        };
        match problem {
            Some(p) => {
                inst.log().error("fmi2Instantiate", &p);
                std::ptr::null_mut()
            }
            None => {
                let c = Box::into_raw(Box::new(inst)) as Fmi2Component;
                handles::add_instance(c);
                c
            }
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// fmi2FreeInstance: frees the instance and the FMU states it made; a pointer that is not a
/// live instance (freed already, or foreign) is ignored.
///
/// # Safety
/// `c` from fmi2Instantiate (or NULL).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    if c.is_null() || !handles::is_instance(c) {
        return;
    }
    let _inside = InFmi::enter();
    let inst = c as *mut Component;
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a live instance (registered, not yet freed).
        if unsafe { &*inst }.permit(Function::FreeInstance).is_err() {
            return;
        }
        let Some(states) = handles::remove_instance(c) else {
            return;
        };
        for s in states {
            // SAFETY: unregistered states of this instance, freed once.
            unsafe { handles::drop_state(s) };
        }
        // SAFETY: a live instance, now unregistered: freed once.
        unsafe { (*inst).kill() };
        drop(unsafe { Box::from_raw(inst) });
    }));
}

/// fmi2SetupExperiment (tolerance is ignored: the step is explicit).
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Fmi2Status {
    with_instance(c, Function::SetupExperiment, |i| {
        i.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))
            .map(ok)
    })
}

/// fmi2EnterInitializationMode.
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, Function::EnterInitializationMode, |i| {
        i.enter_initialization().map(ok)
    })
}

/// fmi2ExitInitializationMode: validates every parameter (all problems in one log line).
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, Function::ExitInitializationMode, |i| {
        i.exit_initialization().map(ok)
    })
}

/// fmi2Terminate.
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, Function::Terminate, |i| i.terminate().map(ok))
}

/// fmi2Reset.
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, Function::Reset, |i| i.reset().map(ok))
}

/// fmi2GetReal.
///
/// # Safety
/// Host contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    with_instance(c, Function::GetReal, |i| {
        // SAFETY: host contract.
        let (vrs, out) = unsafe { (slice(vr, nvr)?, slice_mut(value, nvr)?) };
        i.get_real(vrs, out).map(ok)
    })
}

/// fmi2GetInteger: this FMU has no Integer variables.
///
/// # Safety
/// Host contract: `vr` holds `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *mut Fmi2Integer,
) -> Fmi2Status {
    with_instance(c, Function::GetInteger, |i| {
        // SAFETY: host contract.
        let vrs = unsafe { slice(vr, nvr)? };
        i.no_integers(vrs).map(ok)
    })
}

/// fmi2GetBoolean.
///
/// # Safety
/// Host contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    with_instance(c, Function::GetBoolean, |i| {
        // SAFETY: host contract.
        let (vrs, out) = unsafe { (slice(vr, nvr)?, slice_mut(value, nvr)?) };
        let mut b = vec![false; nvr];
        i.get_boolean(vrs, &mut b)?;
        for (o, x) in out.iter_mut().zip(b) {
            *o = if x { FMI2_TRUE } else { FMI2_FALSE };
        }
        Ok(FMI2_OK)
    })
}

/// fmi2GetString: the returned pointers stay valid until the next fmi2GetString call.
///
/// # Safety
/// Host contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2String,
) -> Fmi2Status {
    with_instance(c, Function::GetString, |i| {
        // SAFETY: host contract.
        let (vrs, out) = unsafe { (slice(vr, nvr)?, slice_mut(value, nvr)?) };
        let strings = i.get_string(vrs)?;
        for (o, s) in out.iter_mut().zip(strings) {
            *o = s.as_ptr();
        }
        Ok(FMI2_OK)
    })
}

/// fmi2SetReal: NaN/Inf → fmi2Error naming the variable; outputs and (after initialization)
/// parameters cannot be set.
///
/// # Safety
/// Host contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Real,
) -> Fmi2Status {
    with_instance(c, Function::SetReal, |i| {
        // SAFETY: host contract.
        let (vrs, vals) = unsafe { (slice(vr, nvr)?, slice(value, nvr)?) };
        i.set_real(vrs, vals).map(ok)
    })
}

/// fmi2SetInteger: this FMU has no Integer variables.
///
/// # Safety
/// Host contract: `vr` holds `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *const Fmi2Integer,
) -> Fmi2Status {
    with_instance(c, Function::SetInteger, |i| {
        // SAFETY: host contract.
        let vrs = unsafe { slice(vr, nvr)? };
        i.no_integers(vrs).map(ok)
    })
}

/// fmi2SetBoolean.
///
/// # Safety
/// Host contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Boolean,
) -> Fmi2Status {
    with_instance(c, Function::SetBoolean, |i| {
        // SAFETY: host contract.
        let (vrs, vals) = unsafe { (slice(vr, nvr)?, slice(value, nvr)?) };
        let b: Vec<bool> = vals.iter().map(|&x| x != 0).collect();
        i.set_boolean(vrs, &b).map(ok)
    })
}

/// fmi2SetString.
///
/// # Safety
/// Host contract: `vr` and `value` hold `nvr` elements, each a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2String,
) -> Fmi2Status {
    with_instance(c, Function::SetString, |i| {
        // SAFETY: host contract.
        let (vrs, vals) = unsafe { (slice(vr, nvr)?, slice(value, nvr)?) };
        let mut strings = Vec::with_capacity(nvr);
        for &p in vals {
            // SAFETY: host contract.
            strings.push(unsafe { c_str(p) }?.ok_or("NULL string value")?.to_string());
        }
        i.set_string(vrs, &strings).map(ok)
    })
}

/// fmi2GetFMUstate: a new state, or (when `*state` is not NULL) overwrite that one, which must
/// be a live state of this FMU.
///
/// # Safety
/// Host contract: `state` points to a writable `fmi2FMUstate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    with_instance(c, Function::GetFmuState, |i| {
        if state.is_null() {
            return Err("NULL FMUstate pointer".into());
        }
        // SAFETY: host contract.
        let slot = unsafe { &mut *state };
        let s = i.get_state()?;
        if slot.is_null() {
            *slot = handles::new_state(c, s) as Fmi2FmuState;
        } else {
            // SAFETY: looked up among the live states.
            unsafe { handles::state(*slot) }?.state = s;
        }
        Ok(FMI2_OK)
    })
}

/// fmi2SetFMUstate (into a fresh instance too: see `Instance::set_state`); a state that is not
/// live (freed, foreign) or fails the checks (`SavedState::validate`) is an error.
///
/// # Safety
/// Host contract: `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    with_instance(c, Function::SetFmuState, |i| {
        // SAFETY: looked up among the live states.
        let s = unsafe { handles::state(state) }?;
        i.set_state(&s.state).map(ok)
    })
}

/// fmi2FreeFMUstate: frees `*state` and sets it to NULL; a state that is not live (freed
/// already, e.g. through a copy of the pointer, or foreign) is an error and is not touched.
///
/// # Safety
/// Host contract: `state` points to an `fmi2FMUstate` (or is NULL).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: Fmi2Component,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    with_instance(c, Function::FreeFmuState, |_| {
        if state.is_null() {
            return Ok(FMI2_OK);
        }
        // SAFETY: host contract.
        let slot = unsafe { &mut *state };
        if !slot.is_null() {
            handles::free_state(*slot)?;
            *slot = std::ptr::null_mut();
        }
        Ok(FMI2_OK)
    })
}

/// fmi2SerializedFMUstateSize.
///
/// # Safety
/// Host contract: `size` writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    with_instance(c, Function::SerializedFmuStateSize, |_| {
        if size.is_null() {
            return Err("NULL size pointer".into());
        }
        // SAFETY: looked up among the live states.
        let s = unsafe { handles::state(state) }?;
        // SAFETY: host contract.
        unsafe { *size = s.state.encoded_len() };
        Ok(FMI2_OK)
    })
}

/// fmi2SerializeFMUstate into the host's buffer of `size` bytes (at least the state's size),
/// written in place: no allocation.
///
/// # Safety
/// Host contract: `bytes` holds `size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    state: Fmi2FmuState,
    bytes: *mut Fmi2Byte,
    size: usize,
) -> Fmi2Status {
    with_instance(c, Function::SerializeFmuState, |_| {
        // SAFETY: looked up among the live states.
        let s = unsafe { handles::state(state) }?;
        let n = s.state.encoded_len();
        if size < n {
            return Err(format!(
                "buffer of {size} bytes is too small for the state of {n} bytes"
            ));
        }
        // SAFETY: host contract.
        let out = unsafe { slice_mut(bytes as *mut u8, n)? };
        s.state.write_to(out);
        Ok(FMI2_OK)
    })
}

/// fmi2DeSerializeFMUstate: checks format version, size, checksum, GUID and the content
/// (`SavedState::from_bytes`); a non-NULL `*state` must be a live state, then overwritten.
///
/// # Safety
/// Host contract: `bytes` holds `size` bytes, `state` is writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    bytes: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    with_instance(c, Function::DeSerializeFmuState, |_| {
        if state.is_null() {
            return Err("NULL FMUstate pointer".into());
        }
        // SAFETY: host contract.
        let b = unsafe { slice(bytes as *const u8, size)? };
        // SAFETY: host contract.
        let slot = unsafe { &mut *state };
        let s = Component::state_from_bytes(b)?;
        if slot.is_null() {
            *slot = handles::new_state(c, s) as Fmi2FmuState;
        } else {
            // SAFETY: looked up among the live states.
            unsafe { handles::state(*slot) }?.state = s;
        }
        Ok(FMI2_OK)
    })
}

/// fmi2GetDirectionalDerivative: not provided (`providesDirectionalDerivative="false"`).
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    _v_unknown: *const Fmi2ValueReference,
    _n_unknown: usize,
    _v_known: *const Fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const Fmi2Real,
    _dv_unknown: *mut Fmi2Real,
) -> Fmi2Status {
    with_instance(c, Function::GetDirectionalDerivative, |_| {
        Err("not provided by this FMU (providesDirectionalDerivative=false)".into())
    })
}

/// fmi2SetRealInputDerivatives: not supported (`canInterpolateInputs="false"`).
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *const Fmi2Real,
) -> Fmi2Status {
    with_instance(c, Function::SetRealInputDerivatives, |_| {
        Err("not supported (canInterpolateInputs=false): inputs are held over a step".into())
    })
}

/// fmi2GetRealOutputDerivatives: not supported (`maxOutputDerivativeOrder="0"`).
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *mut Fmi2Real,
) -> Fmi2Status {
    with_instance(c, Function::GetRealOutputDerivatives, |_| {
        Err("not supported (maxOutputDerivativeOrder=0)".into())
    })
}

/// fmi2DoStep: communication-point continuity, step > 0, inputs finite; internal steps <= dt.
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current: Fmi2Real,
    step: Fmi2Real,
    _no_set_prior: Fmi2Boolean,
) -> Fmi2Status {
    with_instance(c, Function::DoStep, |i| i.do_step(current, step).map(ok))
}

/// fmi2CancelStep: doStep is synchronous, there is nothing to cancel (allowed in no mode: only
/// in stepInProgress, which this FMU never enters).
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, Function::CancelStep, |_| {
        Err("not supported: fmi2DoStep never returns fmi2Pending".into())
    })
}

/// fmi2GetStatus: fmi2Discard — its only status kind, fmi2DoStepStatus, reports an
/// asynchronous doStep, and doStep never returns fmi2Pending.
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    s: Fmi2StatusKind,
    _value: *mut Fmi2Status,
) -> Fmi2Status {
    with_instance(c, Function::GetStatus, |i| {
        discard(
            i,
            Function::GetStatus,
            &format!(
                "status kind {s} is not available: fmi2DoStep is synchronous (never fmi2Pending)"
            ),
        )
    })
}

/// fmi2GetRealStatus: fmi2LastSuccessfulTime gives the communication time; other kinds are
/// not available (fmi2Discard).
///
/// # Safety
/// `c` from fmi2Instantiate, `value` writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    s: Fmi2StatusKind,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    with_instance(c, Function::GetRealStatus, |i| {
        if s != FMI2_LAST_SUCCESSFUL_TIME {
            return discard(
                i,
                Function::GetRealStatus,
                &format!("status kind {s} is not available (only fmi2LastSuccessfulTime)"),
            );
        }
        if value.is_null() {
            return Err("NULL value pointer".into());
        }
        // SAFETY: host contract.
        unsafe { *value = i.time() };
        Ok(FMI2_OK)
    })
}

/// fmi2GetIntegerStatus: fmi2Discard (FMI 2.0 defines no Integer status kind).
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    s: Fmi2StatusKind,
    _value: *mut Fmi2Integer,
) -> Fmi2Status {
    with_instance(c, Function::GetIntegerStatus, |i| {
        discard(
            i,
            Function::GetIntegerStatus,
            &format!("status kind {s} is not available (FMI 2.0 has no Integer status)"),
        )
    })
}

/// fmi2GetBooleanStatus: fmi2Terminated is always false (the FMU never ends a simulation);
/// other kinds are not available (fmi2Discard).
///
/// # Safety
/// `c` from fmi2Instantiate, `value` writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    s: Fmi2StatusKind,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    with_instance(c, Function::GetBooleanStatus, |i| {
        if s != FMI2_TERMINATED {
            return discard(
                i,
                Function::GetBooleanStatus,
                &format!("status kind {s} is not available (only fmi2Terminated)"),
            );
        }
        if value.is_null() {
            return Err("NULL value pointer".into());
        }
        // SAFETY: host contract.
        unsafe { *value = FMI2_FALSE };
        Ok(FMI2_OK)
    })
}

/// fmi2GetStringStatus: fmi2Discard — its status kind, fmi2PendingStatus, describes an
/// asynchronous doStep, and doStep never returns fmi2Pending.
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    s: Fmi2StatusKind,
    _value: *mut Fmi2String,
) -> Fmi2Status {
    with_instance(c, Function::GetStringStatus, |i| {
        discard(
            i,
            Function::GetStringStatus,
            &format!(
                "status kind {s} is not available: fmi2DoStep is synchronous (never fmi2Pending)"
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::RawInstance;
    use crate::vars::{AX, FX};

    #[test]
    fn panic_becomes_fatal() {
        let inst = Box::into_raw(Box::new(Component::new("p", None, None, false))) as Fmi2Component;
        handles::add_instance(inst);
        let s = with_instance(inst, Function::SetupExperiment, |_| panic!("boom"));
        assert_eq!(s, FMI2_FATAL);
        // Fatal instances refuse further calls but can be freed.
        assert_eq!(unsafe { fmi2EnterInitializationMode(inst) }, FMI2_FATAL);
        unsafe { fmi2FreeInstance(inst) };
        // a freed instance is not read again
        assert_eq!(unsafe { fmi2EnterInitializationMode(inst) }, FMI2_ERROR);
        unsafe { fmi2FreeInstance(inst) };
    }

    /// The host logger of [`a_caught_panic_goes_to_the_logger_not_to_stderr`]: prints the text
    /// to stdout (called as the variadic logger with the text as the sixth argument).
    unsafe extern "C" fn print_logger(
        _env: *mut std::ffi::c_void,
        _name: *const c_char,
        _status: Fmi2Status,
        _category: *const c_char,
        _format: *const c_char,
        text: *const c_char,
    ) {
        // SAFETY: a NUL-terminated string from the FMU.
        let t = unsafe { std::ffi::CStr::from_ptr(text) };
        println!("LOGGED {}", t.to_string_lossy());
    }

    /// A panic caught at the C boundary, on the calling thread or on a worker of the FMU's pool,
    /// reaches the instance's logger with its location and nothing reaches stderr; a panic
    /// outside the FMU still prints as usual. Run in a child process (this test binary again),
    /// whose stdout and stderr are checked.
    #[test]
    fn a_caught_panic_goes_to_the_logger_not_to_stderr() {
        const CASE: &str = "TLD_PANIC_HOOK_CHILD";
        if std::env::var(CASE).is_ok() {
            let cb = Fmi2CallbackFunctions {
                logger: crate::testing::as_fmi_logger(print_logger),
                allocate_memory: None,
                free_memory: None,
                step_finished: None,
                component_environment: std::ptr::null_mut(),
            };
            let g = std::ffi::CString::new(guid()).unwrap();
            let c = unsafe {
                fmi2Instantiate(
                    c"p".as_ptr(),
                    FMI2_CO_SIMULATION,
                    g.as_ptr(),
                    std::ptr::null(),
                    &cb,
                    0,
                    0,
                )
            };
            assert_eq!(
                with_instance(c, Function::SetupExperiment, |_| panic!(
                    "boom on the host thread"
                )),
                FMI2_FATAL
            );
            unsafe { fmi2FreeInstance(c) };
            let c = unsafe {
                fmi2Instantiate(
                    c"q".as_ptr(),
                    FMI2_CO_SIMULATION,
                    g.as_ptr(),
                    std::ptr::null(),
                    &cb,
                    0,
                    0,
                )
            };
            let s = with_instance(c, Function::SetupExperiment, |_| {
                crate::pool::run(|| {
                    use rayon::prelude::*;
                    (0..1000).into_par_iter().with_max_len(1).for_each(|k| {
                        if k % 2 == 1 {
                            panic!("boom on a worker");
                        }
                    })
                });
                Ok(FMI2_OK)
            });
            assert_eq!(s, FMI2_FATAL);
            unsafe { fmi2FreeInstance(c) };
            let _ = std::panic::catch_unwind(|| panic!("a panic outside the FMU"));
            println!("CHILD DONE");
            return;
        }
        let out = std::process::Command::new(std::env::current_exe().unwrap())
            .args([
                "exports::tests::a_caught_panic_goes_to_the_logger_not_to_stderr",
                "--exact",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(CASE, "1")
            .output()
            .unwrap();
        let (stdout, stderr) = (
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr),
        );
        assert!(
            out.status.success() && stdout.contains("CHILD DONE"),
            "{stdout}\n{stderr}"
        );
        assert!(
            stdout.contains("LOGGED fmi2SetupExperiment: internal error (panic): boom on the host thread (at fmu/src/exports.rs:"),
            "{stdout}"
        );
        assert!(
            stdout.contains("internal error (panic): boom on a worker"),
            "{stdout}"
        );
        assert!(
            !stderr.contains("boom"),
            "the panic reached stderr:\n{stderr}"
        );
        assert!(stderr.contains("a panic outside the FMU"), "{stderr}");
    }

    #[test]
    fn wrong_guid_gives_null() {
        let c = unsafe {
            fmi2Instantiate(
                c"x".as_ptr(),
                FMI2_CO_SIMULATION,
                c"{0}".as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                0,
                0,
            )
        };
        assert!(c.is_null());
        let g = std::ffi::CString::new(guid()).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                c"x".as_ptr(),
                FMI2_MODEL_EXCHANGE,
                g.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                0,
                0,
            )
        };
        assert!(c.is_null());
        let c = unsafe {
            fmi2Instantiate(
                c"x".as_ptr(),
                FMI2_CO_SIMULATION,
                g.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                0,
                0,
            )
        };
        assert!(!c.is_null());
        unsafe { fmi2FreeInstance(c) };
    }

    #[test]
    fn instances_run_concurrently_in_threads() {
        let run = |ax: f64| -> Vec<u64> {
            let c = RawInstance::initialised(c"t", &[("dp", 0.014), ("dt", 1e-3)]);
            let (vax, vfx) = (AX.0, FX.0);
            (0..5)
                .map(|k| {
                    c.set_real(&[vax], &[ax]);
                    c.do_step(k as f64 * 0.01, 0.01);
                    let mut fx = [0.0];
                    c.get_real(&[vfx], &mut fx);
                    fx[0].to_bits()
                })
                .collect()
        };
        let (a, b) = (run(0.2), run(-0.4));
        let ta = std::thread::spawn(move || run(0.2));
        let tb = std::thread::spawn(move || run(-0.4));
        assert_eq!(ta.join().unwrap(), a);
        assert_eq!(tb.join().unwrap(), b);
    }
}
