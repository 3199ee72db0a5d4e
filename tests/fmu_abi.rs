//! ABI checks of the shipped cdylib: every exported function has exactly the signature of the
//! FMI 2.0 header (as translated by `fmi-sys`'s bindgen: a mismatch does not compile), the
//! callback struct has the header's layout, and the packaged `.so` exports all 34 symbols.

use fmi_sys::fmi2 as sys;
use std::mem::{align_of, offset_of, size_of};
use TunedLiquidDamper::exports::*;
use TunedLiquidDamper::ffi::Fmi2CallbackFunctions;

mod fmu_support;

macro_rules! check {
    ($($f:ident : $t:ident),* $(,)?) => {
        /// Names of the checked functions.
        const NAMES: &[&str] = &[$(stringify!($f)),*];
        #[test]
        fn signatures_match_the_fmi2_header() {
            $( let _: sys::$t = Some($f); )*
            // fmi2Instantiate takes our own callback struct (layout checked below); every
            // other parameter type comes from the header.
            let _: unsafe extern "C" fn(
                sys::fmi2String,
                sys::fmi2Type,
                sys::fmi2String,
                sys::fmi2String,
                *const Fmi2CallbackFunctions,
                sys::fmi2Boolean,
                sys::fmi2Boolean,
            ) -> sys::fmi2Component = fmi2Instantiate;
            assert_eq!(NAMES.len() + 1, 34);
        }
    };
}

check! {
    fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE,
    fmi2GetVersion: fmi2GetVersionTYPE,
    fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE,
    fmi2FreeInstance: fmi2FreeInstanceTYPE,
    fmi2SetupExperiment: fmi2SetupExperimentTYPE,
    fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE,
    fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE,
    fmi2Terminate: fmi2TerminateTYPE,
    fmi2Reset: fmi2ResetTYPE,
    fmi2GetReal: fmi2GetRealTYPE,
    fmi2GetInteger: fmi2GetIntegerTYPE,
    fmi2GetBoolean: fmi2GetBooleanTYPE,
    fmi2GetString: fmi2GetStringTYPE,
    fmi2SetReal: fmi2SetRealTYPE,
    fmi2SetInteger: fmi2SetIntegerTYPE,
    fmi2SetBoolean: fmi2SetBooleanTYPE,
    fmi2SetString: fmi2SetStringTYPE,
    fmi2GetFMUstate: fmi2GetFMUstateTYPE,
    fmi2SetFMUstate: fmi2SetFMUstateTYPE,
    fmi2FreeFMUstate: fmi2FreeFMUstateTYPE,
    fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE,
    fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE,
    fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE,
    fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE,
    fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE,
    fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE,
    fmi2DoStep: fmi2DoStepTYPE,
    fmi2CancelStep: fmi2CancelStepTYPE,
    fmi2GetStatus: fmi2GetStatusTYPE,
    fmi2GetRealStatus: fmi2GetRealStatusTYPE,
    fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE,
    fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE,
    fmi2GetStringStatus: fmi2GetStringStatusTYPE,
}

#[test]
fn callback_struct_layout_matches_the_header() {
    assert_eq!(
        size_of::<Fmi2CallbackFunctions>(),
        size_of::<sys::fmi2CallbackFunctions>()
    );
    assert_eq!(
        align_of::<Fmi2CallbackFunctions>(),
        align_of::<sys::fmi2CallbackFunctions>()
    );
    assert_eq!(
        offset_of!(Fmi2CallbackFunctions, logger),
        offset_of!(sys::fmi2CallbackFunctions, logger)
    );
    assert_eq!(
        offset_of!(Fmi2CallbackFunctions, allocate_memory),
        offset_of!(sys::fmi2CallbackFunctions, allocateMemory)
    );
    assert_eq!(
        offset_of!(Fmi2CallbackFunctions, free_memory),
        offset_of!(sys::fmi2CallbackFunctions, freeMemory)
    );
    assert_eq!(
        offset_of!(Fmi2CallbackFunctions, step_finished),
        offset_of!(sys::fmi2CallbackFunctions, stepFinished)
    );
    assert_eq!(
        offset_of!(Fmi2CallbackFunctions, component_environment),
        offset_of!(sys::fmi2CallbackFunctions, componentEnvironment)
    );
    let _: sys::fmi2CallbackLogger = None::<
        unsafe extern "C" fn(
            *mut std::ffi::c_void,
            *const std::ffi::c_char,
            u32,
            *const std::ffi::c_char,
            *const std::ffi::c_char,
            ...
        ),
    >;
}

#[test]
fn shared_library_exports_all_34_functions() {
    let lib = unsafe { libloading::Library::new(fmu_support::shipped_library()) }.expect("dlopen");
    for name in NAMES.iter().chain(&["fmi2Instantiate"]) {
        let sym: Result<libloading::Symbol<unsafe extern "C" fn()>, _> =
            unsafe { lib.get(name.as_bytes()) };
        assert!(sym.is_ok(), "{name} not exported");
    }
    let version: libloading::Symbol<unsafe extern "C" fn() -> *const std::ffi::c_char> =
        unsafe { lib.get(b"fmi2GetVersion") }.unwrap();
    assert_eq!(
        unsafe { std::ffi::CStr::from_ptr(version()) }
            .to_str()
            .unwrap(),
        "2.0"
    );
}
