//! Every FMI function that takes an instance, called in every mode of the co-simulation state
//! machine through the exported C functions: where the mode table allows it the call does what
//! the function does (fmi2OK, or the function's own documented refusal, [`answer`]); where it
//! does not, the answer is fmi2Error with a log line naming the function and the mode (fmi2Fatal
//! in the fatal mode), the instance stays in its mode, and nothing crashes.

use std::ffi::CString;
use TunedLiquidDamper::exports::*;
use TunedLiquidDamper::ffi::*;
use TunedLiquidDamper::shell::modes::{check, Function, Mode};
use TunedLiquidDamper::testing::{instantiate_logged, make_fatal, Log};
use TunedLiquidDamper::vars::{AX, CEILING, DP, DT, FX, SCREENS};
use TunedLiquidDamper::Component;

/// Coarse numerics: the test checks the FMI behaviour, not the physics.
fn set_coarse(c: Fmi2Component) {
    let (vrs, xs) = ([DP.0, DT.0], [0.014, 1e-3]);
    // SAFETY: a live instance, arrays of two.
    assert_eq!(
        unsafe { fmi2SetReal(c, vrs.as_ptr(), 2, xs.as_ptr()) },
        FMI2_OK
    );
}

/// The mode of a live instance.
fn mode_of(c: Fmi2Component) -> Mode {
    // SAFETY: a live instance of this FMU is a `Component`.
    unsafe { &*(c as *const Component) }.mode()
}

/// Take a step that fails on an initialized instance (ax = 5000 m/s2: even the halved internal
/// steps break the time-step limit): the instance is then in stepFailed.
fn fail_a_step(c: Fmi2Component) {
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2SetReal(c, &AX.0, 1, &5000.0), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.01, FMI2_TRUE), FMI2_ERROR);
    }
    assert_eq!(mode_of(c), Mode::StepFailed);
}

/// A serialized state of a coarse instance after one step that failed ([`fail_a_step`]; the
/// state of the last successful time, saved as stepComplete), and one saved in terminated.
fn failed_and_terminated_states() -> (Vec<u8>, Vec<u8>) {
    let (c, _log) = instantiate_logged("failing", None);
    let save = |c: Fmi2Component| {
        let mut s: Fmi2FmuState = std::ptr::null_mut();
        let mut n = 0;
        // SAFETY: a live instance, writable slots, a buffer of the state's size.
        unsafe {
            assert_eq!(fmi2GetFMUstate(c, &mut s), FMI2_OK);
            assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut n), FMI2_OK);
            let mut b = vec![0u8; n];
            assert_eq!(
                fmi2SerializeFMUstate(c, s, b.as_mut_ptr() as *mut Fmi2Byte, n),
                FMI2_OK
            );
            assert_eq!(fmi2FreeFMUstate(c, &mut s), FMI2_OK);
            b
        }
    };
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        set_coarse(c);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    }
    fail_a_step(c);
    let failed = save(c);
    // SAFETY: a live instance.
    unsafe { assert_eq!(fmi2Terminate(c), FMI2_OK) };
    let terminated = save(c);
    // SAFETY: freed once.
    unsafe { fmi2FreeInstance(c) };
    (failed, terminated)
}

/// Restore serialized state bytes into `c`.
fn restore(c: Fmi2Component, b: &[u8]) {
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    // SAFETY: a live instance, `b.len()` readable bytes, a writable slot.
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(c, b.as_ptr() as *const Fmi2Byte, b.len(), &mut s),
            FMI2_OK
        );
        assert_eq!(fmi2SetFMUstate(c, s), FMI2_OK);
        assert_eq!(fmi2FreeFMUstate(c, &mut s), FMI2_OK);
    }
}

/// A fresh instance brought into `mode` by the FMI calls a host would make (with the coarse
/// numerics, set first, where the mode allows parameters).
fn instance_in(mode: Mode, saved: &(Vec<u8>, Vec<u8>)) -> (Fmi2Component, Box<Log>) {
    let (c, log) = instantiate_logged("walk", None);
    if mode != Mode::Fatal {
        set_coarse(c);
    }
    // SAFETY: a live instance.
    unsafe {
        match mode {
            Mode::Instantiated => {}
            Mode::Fatal => assert_eq!(make_fatal(c), FMI2_FATAL),
            Mode::Initialization => assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK),
            Mode::Error => {
                assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
                assert_eq!(fmi2SetReal(c, &DP.0, 1, &-1.0), FMI2_OK);
                assert_eq!(fmi2ExitInitializationMode(c), FMI2_ERROR);
            }
            Mode::StepComplete | Mode::StepFailed | Mode::Terminated => {
                assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
                assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
                match mode {
                    Mode::StepFailed => fail_a_step(c),
                    Mode::Terminated => restore(c, &saved.1),
                    _ => {}
                }
            }
        }
    }
    assert_eq!(mode_of(c), mode);
    log.lock().unwrap().clear();
    (c, log)
}

/// Call `f` on `c` with arguments a host could pass: `state` is a live FMU state of the
/// instance `owner`, `bytes` a serialized state. `None` for fmi2FreeInstance (no status; the
/// instance is gone).
fn call(
    f: Function,
    c: Fmi2Component,
    owner: Fmi2Component,
    state: Fmi2FmuState,
    bytes: &[u8],
) -> Option<Fmi2Status> {
    let (mut r, mut b, mut i) = (0.0, FMI2_FALSE, 0);
    let mut st = FMI2_OK;
    let mut s: Fmi2String = std::ptr::null();
    let mut slot: Fmi2FmuState = std::ptr::null_mut();
    let mut n = 0usize;
    let mut buf = vec![0u8; bytes.len()];
    let text = CString::new("0.5").unwrap();
    let order = 1;
    // SAFETY: a live instance; every array argument holds the count given with it.
    let status = unsafe {
        match f {
            Function::SetDebugLogging => fmi2SetDebugLogging(c, FMI2_TRUE, 0, std::ptr::null()),
            Function::FreeInstance => {
                fmi2FreeInstance(c);
                return None;
            }
            Function::SetupExperiment => {
                fmi2SetupExperiment(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0)
            }
            Function::EnterInitializationMode => fmi2EnterInitializationMode(c),
            Function::ExitInitializationMode => fmi2ExitInitializationMode(c),
            Function::Terminate => fmi2Terminate(c),
            Function::Reset => fmi2Reset(c),
            Function::GetReal => fmi2GetReal(c, &FX.0, 1, &mut r),
            Function::GetInteger => fmi2GetInteger(c, &AX.0, 1, &mut i),
            Function::GetBoolean => fmi2GetBoolean(c, &CEILING.0, 1, &mut b),
            Function::GetString => fmi2GetString(c, &SCREENS.0, 1, &mut s),
            Function::SetReal => fmi2SetReal(c, &AX.0, 1, &0.1),
            Function::SetInteger => fmi2SetInteger(c, &AX.0, 1, &0),
            Function::SetBoolean => fmi2SetBoolean(c, &CEILING.0, 1, &FMI2_FALSE),
            Function::SetString => fmi2SetString(c, &SCREENS.0, 1, &text.as_ptr()),
            Function::GetFmuState => fmi2GetFMUstate(c, &mut slot),
            Function::SetFmuState => fmi2SetFMUstate(c, state),
            Function::FreeFmuState => {
                // a state of its own to free (where freeing is refused, the owner frees it)
                let mut fresh: Fmi2FmuState = std::ptr::null_mut();
                assert_eq!(fmi2GetFMUstate(owner, &mut fresh), FMI2_OK);
                fmi2FreeFMUstate(c, &mut fresh)
            }
            Function::SerializedFmuStateSize => fmi2SerializedFMUstateSize(c, state, &mut n),
            Function::SerializeFmuState => {
                fmi2SerializeFMUstate(c, state, buf.as_mut_ptr() as *mut Fmi2Byte, buf.len())
            }
            Function::DeSerializeFmuState => fmi2DeSerializeFMUstate(
                c,
                bytes.as_ptr() as *const Fmi2Byte,
                bytes.len(),
                &mut slot,
            ),
            Function::GetDirectionalDerivative => {
                fmi2GetDirectionalDerivative(c, &FX.0, 1, &AX.0, 1, &1.0, &mut r)
            }
            Function::SetRealInputDerivatives => {
                fmi2SetRealInputDerivatives(c, &AX.0, 1, &order, &0.0)
            }
            Function::GetRealOutputDerivatives => {
                fmi2GetRealOutputDerivatives(c, &FX.0, 1, &order, &mut r)
            }
            Function::DoStep => fmi2DoStep(c, 0.0, 1e-3, FMI2_TRUE),
            Function::CancelStep => fmi2CancelStep(c),
            Function::GetStatus => fmi2GetStatus(c, FMI2_DO_STEP_STATUS, &mut st),
            Function::GetRealStatus => fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, &mut r),
            Function::GetIntegerStatus => fmi2GetIntegerStatus(c, FMI2_DO_STEP_STATUS, &mut i),
            Function::GetBooleanStatus => fmi2GetBooleanStatus(c, FMI2_TERMINATED, &mut b),
            Function::GetStringStatus => fmi2GetStringStatus(c, FMI2_PENDING_STATUS, &mut s),
        }
    };
    Some(status)
}

/// What a call the table allows answers with the arguments of [`call`]: fmi2OK, but fmi2Error
/// from the functions this FMU does not provide (no Integer variables, no derivatives), from a
/// setter given a parameter after initialization, and from fmi2SetFMUstate with invalid
/// parameters (mode error); fmi2Discard from the status kinds it cannot report.
fn answer(f: Function, mode: Mode) -> Fmi2Status {
    use Function::*;
    match f {
        GetInteger
        | SetInteger
        | GetDirectionalDerivative
        | SetRealInputDerivatives
        | GetRealOutputDerivatives => FMI2_ERROR,
        SetBoolean | SetString if mode == Mode::StepComplete => FMI2_ERROR,
        SetFmuState if mode == Mode::Error => FMI2_ERROR,
        GetStatus | GetIntegerStatus | GetStringStatus => FMI2_DISCARD,
        _ => FMI2_OK,
    }
}

#[test]
fn every_function_in_every_mode_follows_the_mode_table() {
    let saved = failed_and_terminated_states();
    // a live state for the state functions: a coarse instance at rest, kept for the whole test
    let (owner, _owner_log) = instance_in(Mode::StepComplete, &saved);
    let mut state: Fmi2FmuState = std::ptr::null_mut();
    // SAFETY: a live instance, a writable slot.
    assert_eq!(unsafe { fmi2GetFMUstate(owner, &mut state) }, FMI2_OK);
    let mut allowed_calls = 0;
    for mode in Mode::ALL {
        for &f in Function::ALL {
            let (c, log) = instance_in(mode, &saved);
            let status = call(f, c, owner, state, &saved.0);
            let lines: Vec<String> = log
                .lock()
                .unwrap()
                .iter()
                .map(|(_, _, m)| m.clone())
                .collect();
            let misuse = lines.iter().any(|l| {
                l.contains("is not allowed in mode")
                    || l.contains("only fmi2FreeInstance is allowed")
            });
            let case = format!("{} in {mode:?}: status {status:?}, log {lines:?}", f.name());
            if check(f, mode).is_ok() {
                allowed_calls += 1;
                assert!(!misuse, "allowed, yet refused as a misuse: {case}");
                assert_ne!(status, Some(FMI2_FATAL), "{case}");
                // fmi2FreeInstance answers nothing
                if let Some(status) = status {
                    assert_eq!(status, answer(f, mode), "{case}");
                    if status != FMI2_OK {
                        // the function's own answer, logged under its name
                        let own = format!("{}: ", f.name());
                        assert!(lines.iter().any(|l| l.starts_with(&own)), "{case}");
                    }
                }
            } else if mode == Mode::Fatal {
                assert_eq!(status, Some(FMI2_FATAL), "{case}");
                assert_eq!(
                    lines,
                    [format!(
                        "{}: the instance had a fatal error; only fmi2FreeInstance is allowed",
                        f.name()
                    )],
                    "{case}"
                );
            } else {
                assert_eq!(status, Some(FMI2_ERROR), "{case}");
                assert_eq!(lines.len(), 1, "{case}");
                assert!(
                    lines[0].starts_with(&format!(
                        "{0}: {0} is not allowed in mode {mode:?} (allowed in: ",
                        f.name()
                    )),
                    "{case}"
                );
                assert_eq!(mode_of(c), mode, "a refused call changed the mode: {case}");
            }
            if f != Function::FreeInstance {
                // SAFETY: a live instance, freed once.
                unsafe { fmi2FreeInstance(c) };
            }
        }
    }
    // SAFETY: freed once (with the state it made).
    unsafe { fmi2FreeInstance(owner) };
    println!("{allowed_calls} allowed calls");
    assert!(allowed_calls > 100);
}
