//! The FMI 2.0 call sequence on this crate's exported functions, for its tests, examples and
//! benchmarks (feature `testing`; not part of the shipped FMU's interface): instantiate, set up,
//! initialise with Real parameters, step, read, free (each call asserts `fmi2OK`); an instance
//! whose log messages are collected; an internal error on demand.

use crate::exports::*;
use crate::ffi::*;
use crate::shell::modes::Function;
use crate::shell::scalar::{RealVr, StringVr, TypedVr};
use crate::vars::VARIABLES;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

/// Messages an instance logged: (status, category, text).
pub type Log = Mutex<Vec<(Fmi2Status, String, String)>>;

/// The host logger of [`instantiate_logged`] ([`as_fmi_logger`]).
unsafe extern "C" fn collect(
    env: *mut c_void,
    _name: *const c_char,
    status: Fmi2Status,
    category: *const c_char,
    _format: *const c_char,
    text: *const c_char,
) {
    // SAFETY: env is the Log of the instance (see `instantiate_logged`); strings are
    // NUL-terminated.
    unsafe {
        let log = &*(env as *const Log);
        let cat = CStr::from_ptr(category).to_string_lossy().into_owned();
        let msg = CStr::from_ptr(text).to_string_lossy().into_owned();
        log.lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((status, cat, msg));
    }
}

/// A host logger of six fixed arguments: env, instance name, status, category, format, and the
/// message text (the FMU calls its logger with the format "%s" and the text).
pub type TextLogger = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    Fmi2Status,
    *const c_char,
    *const c_char,
    *const c_char,
);

/// `f` as the variadic FMI logger. A variadic call passes its first variadic argument like a
/// sixth fixed one on x86-64 and aarch64, so `f` receives the text.
pub fn as_fmi_logger(f: TextLogger) -> Fmi2CallbackLogger {
    // SAFETY: a six-argument extern "C" function called as the variadic logger (see above).
    Some(unsafe {
        std::mem::transmute::<
            *const (),
            unsafe extern "C" fn(
                *mut c_void,
                *const c_char,
                Fmi2Status,
                *const c_char,
                *const c_char,
                ...
            ),
        >(f as *const ())
    })
}

/// `fmi2Instantiate` as a co-simulation of this FMU with logging on, `resources` as the
/// fmuResourceLocation, and a logger that collects every message into the returned log, which
/// must outlive the instance.
pub fn instantiate_logged(name: &str, resources: Option<&str>) -> (Fmi2Component, Box<Log>) {
    let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
    let callbacks = Fmi2CallbackFunctions {
        logger: as_fmi_logger(collect),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: &*log as *const Log as *mut c_void,
    };
    let guid = CString::new(crate::guid()).expect("GUID without NUL");
    let name = CString::new(name).expect("name without NUL");
    let resources = resources.map(|r| CString::new(r).expect("resources without NUL"));
    // SAFETY: valid strings and callbacks; the log outlives the instance (the caller's duty).
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            resources.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
            &callbacks,
            FMI2_FALSE,
            FMI2_TRUE,
        )
    };
    assert!(!c.is_null(), "fmi2Instantiate returned NULL");
    (c, log)
}

/// An internal error (a panic) inside fmi2Reset on `c`, caught at the C boundary as any panic
/// inside the FMU: the instance becomes fatal; returns the status (fmi2Fatal).
pub fn make_fatal(c: Fmi2Component) -> Fmi2Status {
    crate::exports::with_instance(c, Function::Reset, |_| {
        panic!("an internal error on demand")
    })
}

/// One co-simulation instance, freed on drop.
pub struct RawInstance(Fmi2Component);

impl RawInstance {
    /// `fmi2Instantiate` as a co-simulation of this FMU (its GUID), without resources, callbacks
    /// or logging; then `fmi2SetupExperiment` (t0 = 0), `fmi2EnterInitializationMode`, the Real
    /// `params` by name, `fmi2ExitInitializationMode`.
    pub fn initialised(name: &CStr, params: &[(&str, f64)]) -> Self {
        let guid = CString::new(crate::guid()).expect("GUID without NUL");
        // SAFETY: NUL-terminated strings valid for the call; NULL resources and callbacks are
        // allowed by this FMU.
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate returned NULL");
        let me = Self(c);
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(
                fmi2SetupExperiment(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
                FMI2_OK
            );
            assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        }
        let (names, values): (Vec<&str>, Vec<f64>) = params.iter().copied().unzip();
        me.set_real(&vrs(&names), &values);
        // SAFETY: a live instance.
        assert_eq!(unsafe { fmi2ExitInitializationMode(c) }, FMI2_OK);
        me
    }

    /// The component pointer, for calls this type does not wrap.
    pub fn component(&self) -> Fmi2Component {
        self.0
    }

    /// `fmi2SetReal`.
    pub fn set_real(&self, vrs: &[Fmi2ValueReference], values: &[f64]) {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: a live instance; buffers of matching length.
        let s = unsafe { fmi2SetReal(self.0, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        assert_eq!(s, FMI2_OK, "fmi2SetReal");
    }

    /// `fmi2GetReal` into `out`.
    pub fn get_real(&self, vrs: &[Fmi2ValueReference], out: &mut [f64]) {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: a live instance; buffers of matching length.
        let s = unsafe { fmi2GetReal(self.0, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(s, FMI2_OK, "fmi2GetReal");
    }

    /// `fmi2DoStep(t, h)` (no earlier state kept).
    pub fn do_step(&self, t: f64, h: f64) {
        // SAFETY: a live instance.
        let s = unsafe { fmi2DoStep(self.0, t, h, FMI2_TRUE) };
        assert_eq!(s, FMI2_OK, "fmi2DoStep(t = {t}, h = {h})");
    }
}

impl Drop for RawInstance {
    fn drop(&mut self) {
        // SAFETY: a live instance, freed once.
        unsafe { fmi2FreeInstance(self.0) }
    }
}

/// The value reference of the variable `name`, as a host finds it in the model description
/// (panics if there is none). The FMU itself uses the constants of [`crate::vars`].
pub fn vr_of(name: &str) -> Fmi2ValueReference {
    let i = VARIABLES.iter().position(|v| v.name == name);
    i.unwrap_or_else(|| panic!("no variable {name}")) as Fmi2ValueReference
}

/// The value references of `names`.
pub fn vrs(names: &[&str]) -> Vec<Fmi2ValueReference> {
    names.iter().map(|n| vr_of(n)).collect()
}

/// A [`crate::Component`] (the safe Rust side of the FMI calls, no logger) named `name`, with
/// the Real parameters `reals` and the String parameters `strings` set, initialised at t = 0.
pub fn initialised_component(
    name: &str,
    reals: &[(RealVr, f64)],
    strings: &[(StringVr, &str)],
) -> crate::Component {
    let mut i = crate::Component::new(name, None, None, false);
    let (vrs, values): (Vec<_>, Vec<f64>) = reals.iter().map(|&(v, x)| (v.vr(), x)).unzip();
    i.set_real(&vrs, &values).expect("fmi2SetReal");
    let (vrs, texts): (Vec<_>, Vec<String>) = strings
        .iter()
        .map(|&(v, s)| (v.vr(), s.to_string()))
        .unzip();
    i.set_string(&vrs, &texts).expect("fmi2SetString");
    i.enter_initialization()
        .expect("fmi2EnterInitializationMode");
    i.exit_initialization().expect("fmi2ExitInitializationMode");
    i
}
