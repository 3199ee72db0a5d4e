//! The FMI 2.0 call sequence on this crate's exported functions, for its tests, examples and
//! benchmarks (feature `testing`; not part of the shipped FMU's interface): instantiate, set up,
//! initialise with Real parameters, step, read, free. Each call asserts `fmi2OK`.

use crate::exports::*;
use crate::ffi::*;
use crate::vars::vr_of;
use std::ffi::{CStr, CString};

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

/// The value references of `names`.
pub fn vrs(names: &[&str]) -> Vec<Fmi2ValueReference> {
    names.iter().map(|n| vr_of(n)).collect()
}
