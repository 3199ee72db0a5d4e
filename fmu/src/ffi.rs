//! The FMI 2.0 C types this FMU needs, written out by hand (`fmi2TypesPlatform.h`,
//! `fmi2FunctionTypes.h`) so the shipped cdylib does not depend on bindgen.
//!
//! The aliases follow the C header one to one; `tests/fmu_abi.rs` assigns every exported function
//! to the matching `fmi_sys::fmi2::fmi2…TYPE` pointer type, so a signature mismatch is a compile
//! error there.

use std::os::raw::{c_char, c_int, c_uint, c_void};

/// `fmi2Component`: the opaque instance pointer handed to the host.
pub type Fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the host's opaque pointer passed back to its callbacks.
pub type Fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: an opaque saved FMU state.
pub type Fmi2FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type Fmi2ValueReference = c_uint;
/// `fmi2Real`.
pub type Fmi2Real = f64;
/// `fmi2Integer`.
pub type Fmi2Integer = c_int;
/// `fmi2Boolean` (an `int`: 0 false, anything else true).
pub type Fmi2Boolean = c_int;
/// `fmi2String`: a NUL-terminated UTF-8 string owned by whoever passes it.
pub type Fmi2String = *const c_char;
/// `fmi2Byte`.
pub type Fmi2Byte = c_char;
/// `fmi2Status` (a C enum, passed as an unsigned int like bindgen's translation).
pub type Fmi2Status = c_uint;
/// `fmi2Type`: model exchange or co-simulation.
pub type Fmi2Type = c_uint;
/// `fmi2StatusKind` for the fmi2Get*Status functions.
pub type Fmi2StatusKind = c_uint;

/// `fmi2True`.
pub const FMI2_TRUE: Fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: Fmi2Boolean = 0;

/// `fmi2OK`.
pub const FMI2_OK: Fmi2Status = 0;
/// `fmi2Warning`.
pub const FMI2_WARNING: Fmi2Status = 1;
/// `fmi2Discard`.
pub const FMI2_DISCARD: Fmi2Status = 2;
/// `fmi2Error`.
pub const FMI2_ERROR: Fmi2Status = 3;
/// `fmi2Fatal`.
pub const FMI2_FATAL: Fmi2Status = 4;
/// `fmi2Pending` (never returned: this FMU does not run asynchronously).
pub const FMI2_PENDING: Fmi2Status = 5;

/// The C name of a status (`fmi2OK` … `fmi2Pending`), for messages of hosts and tests.
pub fn status_name(s: Fmi2Status) -> &'static str {
    match s {
        FMI2_OK => "fmi2OK",
        FMI2_WARNING => "fmi2Warning",
        FMI2_DISCARD => "fmi2Discard",
        FMI2_ERROR => "fmi2Error",
        FMI2_FATAL => "fmi2Fatal",
        FMI2_PENDING => "fmi2Pending",
        _ => "unknown fmi2Status",
    }
}

/// `fmi2ModelExchange`.
pub const FMI2_MODEL_EXCHANGE: Fmi2Type = 0;
/// `fmi2CoSimulation`.
pub const FMI2_CO_SIMULATION: Fmi2Type = 1;

/// `fmi2DoStepStatus`.
pub const FMI2_DO_STEP_STATUS: Fmi2StatusKind = 0;
/// `fmi2PendingStatus`.
pub const FMI2_PENDING_STATUS: Fmi2StatusKind = 1;
/// `fmi2LastSuccessfulTime`.
pub const FMI2_LAST_SUCCESSFUL_TIME: Fmi2StatusKind = 2;
/// `fmi2Terminated`.
pub const FMI2_TERMINATED: Fmi2StatusKind = 3;

/// `fmi2CallbackLogger`: variadic printf-style logger of the host. This FMU always passes the
/// format `"%s"` and the message as the one argument, so `%` in user text is harmless.
pub type Fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        env: Fmi2ComponentEnvironment,
        instance_name: Fmi2String,
        status: Fmi2Status,
        category: Fmi2String,
        message: Fmi2String,
        ...
    ),
>;
/// `fmi2CallbackAllocateMemory` (not used: Rust allocates; `canNotUseMemoryManagementFunctions`).
pub type Fmi2CallbackAllocateMemory =
    Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
/// `fmi2CallbackFreeMemory` (not used).
pub type Fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
/// `fmi2StepFinished` (not used: doStep is synchronous).
pub type Fmi2StepFinished =
    Option<unsafe extern "C" fn(env: Fmi2ComponentEnvironment, status: Fmi2Status)>;

/// `fmi2CallbackFunctions`, passed by pointer to fmi2Instantiate.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct Fmi2CallbackFunctions {
    /// Logger (may be NULL: then nothing is logged).
    pub logger: Fmi2CallbackLogger,
    /// Host allocator.
    pub allocate_memory: Fmi2CallbackAllocateMemory,
    /// Host deallocator.
    pub free_memory: Fmi2CallbackFreeMemory,
    /// Asynchronous step-finished notification.
    pub step_finished: Fmi2StepFinished,
    /// Host pointer handed back to the logger.
    pub component_environment: Fmi2ComponentEnvironment,
}
