//! No input ends the host: oversized scenes, corrupted and stale FMU states, unreadable scene
//! files and misused status functions each give `fmi2Error` (or `fmi2Discard` where FMI 2.0 says
//! so) with a log line, never a signal, a hang or `fmi2Fatal`.
//!
//! The cases that could kill or hang the process run in a child process (this test binary run
//! again with one case selected by an environment variable) under an address-space limit
//! (`ulimit -v`) and a time limit; the parent asserts that the child exited normally and that
//! the case printed the expected status.

#![cfg(target_os = "linux")]

use std::ffi::CString;
use std::os::unix::process::ExitStatusExt;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use TunedLiquidDamper::exports::*;
use TunedLiquidDamper::ffi::*;
use TunedLiquidDamper::testing::{instantiate_logged, vr_of, Log};

/// Environment variable that selects the case a child process runs.
const CHILD_CASE: &str = "TLD_ROBUSTNESS_CASE";

/// Address-space limit of the child processes: 8 GiB.
const LIMIT_KIB: u64 = 8 << 20;

/// One FMU instance with a log collector, freed on drop.
struct Fmu {
    c: Fmi2Component,
    log: Box<Log>,
}

impl Fmu {
    fn new(name: &str) -> Fmu {
        Fmu::with_resources(name, None)
    }

    fn with_resources(name: &str, resources: Option<&str>) -> Fmu {
        let (c, log) = instantiate_logged(name, resources);
        Fmu { c, log }
    }

    fn text(&self) -> String {
        let log = self.log.lock().unwrap();
        let lines: Vec<String> = log.iter().map(|(_, c, m)| format!("[{c}] {m}")).collect();
        lines.join("\n")
    }

    fn errors(&self) -> usize {
        let log = self.log.lock().unwrap();
        log.iter().filter(|(s, _, _)| *s == FMI2_ERROR).count()
    }

    fn set_reals(&self, vals: &[(&str, f64)]) -> Fmi2Status {
        let vrs: Vec<u32> = vals.iter().map(|(n, _)| vr_of(n)).collect();
        let xs: Vec<f64> = vals.iter().map(|(_, x)| *x).collect();
        // SAFETY: matching arrays of vals.len() elements.
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), xs.as_ptr()) }
    }

    fn set_string(&self, name: &str, value: &str) -> Fmi2Status {
        let v = CString::new(value).unwrap();
        let p = v.as_ptr();
        // SAFETY: one value reference, one string.
        unsafe { fmi2SetString(self.c, &vr_of(name), 1, &p) }
    }

    /// Enter initialization, set the Reals (and the scene string), exit initialization.
    fn init(&self, reals: &[(&str, f64)], scene: Option<&str>) -> Fmi2Status {
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
            assert_eq!(fmi2EnterInitializationMode(self.c), FMI2_OK);
        }
        assert_eq!(self.set_reals(reals), FMI2_OK);
        if let Some(s) = scene {
            assert_eq!(self.set_string("scene", s), FMI2_OK);
        }
        // SAFETY: a live instance.
        unsafe { fmi2ExitInitializationMode(self.c) }
    }

    fn step(&self, t: f64, h: f64) -> Fmi2Status {
        // SAFETY: a live instance.
        unsafe { fmi2DoStep(self.c, t, h, 1) }
    }

    fn get_state(&self) -> Fmi2FmuState {
        let mut s: Fmi2FmuState = std::ptr::null_mut();
        // SAFETY: a live instance, a writable slot.
        assert_eq!(unsafe { fmi2GetFMUstate(self.c, &mut s) }, FMI2_OK);
        s
    }

    fn serialize(&self, s: Fmi2FmuState) -> Vec<u8> {
        let mut n = 0usize;
        // SAFETY: a live instance and state.
        unsafe {
            assert_eq!(fmi2SerializedFMUstateSize(self.c, s, &mut n), FMI2_OK);
            let mut b = vec![0u8; n];
            assert_eq!(
                fmi2SerializeFMUstate(self.c, s, b.as_mut_ptr() as *mut Fmi2Byte, n),
                FMI2_OK
            );
            b
        }
    }

    /// Deserialize into a new state: its status and the state (NULL unless fmi2OK).
    fn deserialize(&self, b: &[u8]) -> (Fmi2Status, Fmi2FmuState) {
        let mut s: Fmi2FmuState = std::ptr::null_mut();
        // SAFETY: b.len() readable bytes, a writable slot.
        let st = unsafe {
            fmi2DeSerializeFMUstate(self.c, b.as_ptr() as *const Fmi2Byte, b.len(), &mut s)
        };
        (st, s)
    }

    fn set_state(&self, s: Fmi2FmuState) -> Fmi2Status {
        // SAFETY: a live instance; the state pointer is the test's subject.
        unsafe { fmi2SetFMUstate(self.c, s) }
    }

    fn free_state(&self, s: &mut Fmi2FmuState) -> Fmi2Status {
        // SAFETY: a live instance; the state pointer is the test's subject.
        unsafe { fmi2FreeFMUstate(self.c, s) }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: created by fmi2Instantiate, freed once.
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// Coarse numerics: these tests check the FMI behaviour, not the physics.
const COARSE: [(&str, f64); 2] = [("dp", 0.014), ("dt", 1.0e-3)];

/// An initialised coarse instance after a few steps under a horizontal shake.
fn stepped(name: &str) -> Fmu {
    let f = Fmu::new(name);
    assert_eq!(f.init(&COARSE, None), FMI2_OK, "{}", f.text());
    for k in 0..5 {
        assert_eq!(f.set_reals(&[("ax", 0.5)]), FMI2_OK);
        assert_eq!(f.step(k as f64 * 0.01, 0.01), FMI2_OK, "{}", f.text());
    }
    f
}

/// Outcome of one child process.
struct Child {
    signal: Option<i32>,
    code: Option<i32>,
    timed_out: bool,
    stdout: String,
    stderr: String,
}

/// Run this test binary again with only `test` selected and `case` in [`CHILD_CASE`], under the
/// address-space limit `limit_kib` and a time limit.
fn run_child(test: &str, case: &str, limit_kib: u64, timeout: Duration) -> Child {
    let exe = std::env::current_exe().unwrap();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {limit_kib} && exec \"$0\" {test} --exact --nocapture --test-threads=1"
        ))
        .arg(exe)
        .env(CHILD_CASE, case)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn the child");
    let start = Instant::now();
    let mut timed_out = false;
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > timeout {
            child.kill().ok();
            timed_out = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    Child {
        signal: out.status.signal(),
        code: out.status.code(),
        timed_out,
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Assert that the child ran `case` to its end, printing `RESULT <case> <status>`.
fn assert_child_result(c: &Child, case: &str, status: &str) {
    let line = format!("RESULT {case} {status}");
    assert!(
        !c.timed_out && c.signal.is_none() && c.code == Some(0) && c.stdout.contains(&line),
        "case {case}: timed out {}, signal {:?}, exit code {:?} (expected a normal exit printing \
         '{line}')\nstdout:\n{}\nstderr:\n{}",
        c.timed_out,
        c.signal,
        c.code,
        c.stdout,
        c.stderr
    );
}

/// A scene file in a fresh temporary directory.
fn scene_file(name: &str, text: &str) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    (dir, p.display().to_string())
}

/// Scenes that ask for more than any host has: each ends in fmi2Error at
/// fmi2ExitInitializationMode (the first status that is not fmi2OK is printed).
fn oversized_case(case: &str) -> Fmi2Status {
    let f = Fmu::new(case);
    let status = match case {
        "length_1e4" => f.init(&[("L", 1.0e4)], None),
        "dp_1e-4_dt_1e-6" => f.init(&[("dp", 1.0e-4), ("dt", 1.0e-6)], None),
        "wall_layers_1e8" => {
            let (_dir, path) = scene_file("layers.toml", "[walls]\nlayers = 100000000\n");
            f.init(&COARSE, Some(&path))
        }
        "particle_at_1e9_m" => {
            // a serialized state, sealed again after one particle moved to x = 1e9 m
            let a = stepped("a");
            let st = a.get_state();
            let mut blob = a.serialize(st);
            let (x0, _) = positions(&blob);
            blob[x0 + 8 * 7..x0 + 8 * 8].copy_from_slice(&1e9f64.to_le_bytes());
            reseal(&mut blob);
            assert_eq!(f.init(&COARSE, None), FMI2_OK);
            let (d, mut s) = f.deserialize(&blob);
            if d == FMI2_OK {
                let set = f.set_state(s);
                f.free_state(&mut s);
                set
            } else {
                d
            }
        }
        "within_bounds_beyond_memory" => {
            // 900 000 fluid particles: inside the bounds, about 2 GB, beyond this child's 1 GiB;
            // from the lattice (the default settled start of that many particles is refused by
            // its own cost bound before any allocation)
            let lattice = "[initial]\nsettle = 0.0\n";
            f.init(
                &[("L", 3.0), ("h", 0.3), ("dp", 1e-3), ("dt", 5e-5)],
                Some(lattice),
            )
        }
        _ => panic!("unknown case {case}"),
    };
    println!("log of {case}:\n{}", f.text());
    if status == FMI2_ERROR {
        assert!(f.errors() > 0, "an fmi2Error without a log line");
    }
    status
}

#[test]
fn oversized_scenes_end_in_fmi2_error_under_an_address_space_limit() {
    const TEST: &str = "oversized_scenes_end_in_fmi2_error_under_an_address_space_limit";
    if let Ok(case) = std::env::var(CHILD_CASE) {
        let s = oversized_case(&case);
        println!("RESULT {case} {}", status_name(s));
        return;
    }
    for case in [
        "length_1e4",
        "dp_1e-4_dt_1e-6",
        "wall_layers_1e8",
        "particle_at_1e9_m",
    ] {
        let c = run_child(TEST, case, LIMIT_KIB, Duration::from_secs(120));
        assert_child_result(&c, case, "fmi2Error");
        let needle = match case {
            "wall_layers_1e8" => "walls.layers",
            "particle_at_1e9_m" => "outside the simulated domain",
            _ => "fluid particles, more than the bound",
        };
        assert!(
            c.stdout.contains(needle),
            "{case}: no '{needle}' in\n{}",
            c.stdout
        );
    }
    // a scene inside the bounds but beyond the memory the process may have: the allocations
    // are fallible
    let case = "within_bounds_beyond_memory";
    let c = run_child(TEST, case, 1 << 20, Duration::from_secs(120));
    assert_child_result(&c, case, "fmi2Error");
    assert!(c.stdout.contains("out of memory"), "{}", c.stdout);
}

/// Seal a serialized state again (its last 8 bytes are the checksum of the others).
fn reseal(b: &mut [u8]) {
    let n = b.len() - 8;
    let sum = TunedLiquidDamper::checksum::checksum(&b[..n]);
    b[n..].copy_from_slice(&sum.to_le_bytes());
}

/// A small deterministic generator (xorshift64*) for the corruption positions.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Deserialize `bad` into `f` and, if accepted, set and step it: the statuses.
fn try_corrupted(f: &Fmu, bad: &[u8]) -> (Fmi2Status, Fmi2Status, Fmi2Status) {
    let (d, mut s) = f.deserialize(bad);
    if d != FMI2_OK {
        return (d, FMI2_OK, FMI2_OK);
    }
    let set = f.set_state(s);
    let step = if set == FMI2_OK {
        // SAFETY: a live instance.
        let mut t = 0.0;
        unsafe { fmi2GetRealStatus(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) };
        f.step(t, 0.01)
    } else {
        FMI2_OK
    };
    f.free_state(&mut s);
    (d, set, step)
}

#[test]
fn every_single_corrupted_byte_of_a_serialized_state_is_refused() {
    let a = stepped("a");
    let st = a.get_state();
    let blob = a.serialize(st);
    let b = stepped("b");
    // the intact state restores
    let (d, set, step) = try_corrupted(&b, &blob);
    assert_eq!((d, set, step), (FMI2_OK, FMI2_OK, FMI2_OK), "{}", b.text());
    let mut rng = Rng(0x05ee_d0f5_7a7e);
    let mut accepted = Vec::new();
    for _ in 0..60 {
        let k = rng.below(blob.len());
        let mut bad = blob.clone();
        bad[k] ^= 1 + rng.below(255) as u8;
        let errors = b.errors();
        let r = try_corrupted(&b, &bad);
        if r.0 != FMI2_ERROR {
            accepted.push((k, r));
        } else {
            assert!(
                b.errors() > errors,
                "byte {k}: fmi2Error without a log line"
            );
        }
    }
    assert!(
        accepted.is_empty(),
        "{} of 60 single-byte corruptions accepted (byte, statuses of deserialize, set, step): {accepted:?}",
        accepted.len()
    );
}

/// Offset in a serialized FMU state of the fluid x positions (the solver block's first array)
/// and the particle count.
fn positions(blob: &[u8]) -> (usize, usize) {
    let at = blob
        .windows(7)
        .position(|w| w == b"TLDSTAT")
        .expect("the solver block");
    let n = u64::from_le_bytes(blob[at + 8..at + 16].try_into().unwrap()) as usize;
    assert_eq!(blob[at + 7], b'4', "solver state version");
    // magic, five u64 words, time, four forces, four domain bounds
    (at + 8 + 5 * 8 + 8 + 4 * 8 + 4 * 8, n)
}

#[test]
fn exponent_bit_flips_in_positions_are_refused() {
    let a = stepped("a");
    let st = a.get_state();
    let blob = a.serialize(st);
    let (x0, n) = positions(&blob);
    let b = stepped("b");
    let mut rng = Rng(0x000f_11b5);
    let mut accepted = Vec::new();
    for _ in 0..40 {
        // particle k's x or z (the second array), one of the 11 exponent bits 52..62
        let k = rng.below(n) + n * rng.below(2);
        let bit = 52 + rng.below(11);
        let mut bad = blob.clone();
        let off = x0 + 8 * k + bit / 8;
        bad[off] ^= 1 << (bit % 8);
        let r = try_corrupted(&b, &bad);
        if r.0 != FMI2_ERROR {
            accepted.push((k, bit, r));
        }
    }
    assert!(
        accepted.is_empty(),
        "{} of 40 exponent-bit flips accepted (value index, bit, statuses of deserialize, set, step): {accepted:?}",
        accepted.len()
    );
}

#[test]
fn status_functions_discard_what_they_cannot_report() {
    let f = stepped("status");
    let mut st: Fmi2Status = 0;
    let mut i: Fmi2Integer = 0;
    let mut s: Fmi2String = std::ptr::null();
    let mut r = 0.0;
    let mut b: Fmi2Boolean = 0;
    // SAFETY: a live instance, writable values.
    unsafe {
        assert_eq!(
            fmi2GetStatus(f.c, FMI2_DO_STEP_STATUS, &mut st),
            FMI2_DISCARD
        );
        assert_eq!(
            fmi2GetStringStatus(f.c, FMI2_PENDING_STATUS, &mut s),
            FMI2_DISCARD
        );
        assert_eq!(
            fmi2GetIntegerStatus(f.c, FMI2_DO_STEP_STATUS, &mut i),
            FMI2_DISCARD
        );
        assert_eq!(
            fmi2GetRealStatus(f.c, FMI2_DO_STEP_STATUS, &mut r),
            FMI2_DISCARD
        );
        assert_eq!(
            fmi2GetBooleanStatus(f.c, FMI2_PENDING_STATUS, &mut b),
            FMI2_DISCARD
        );
        // what the FMU can report
        assert_eq!(
            fmi2GetRealStatus(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut r),
            FMI2_OK
        );
        assert!((r - 0.05).abs() < 1e-12);
        assert_eq!(fmi2GetBooleanStatus(f.c, FMI2_TERMINATED, &mut b), FMI2_OK);
        assert_eq!(b, FMI2_FALSE);
    }
    // the instance goes on
    assert_eq!(f.step(0.05, 0.01), FMI2_OK);
}

/// The stale-pointer cases, run in a child: a double free or a foreign pointer may crash it.
fn stale_state_case(case: &str) -> Fmi2Status {
    let f = stepped(case);
    let s = stale_state_step(&f, case);
    println!("log of {case}:\n{}", f.text());
    s
}

fn stale_state_step(f: &Fmu, case: &str) -> Fmi2Status {
    match case {
        "free_twice_through_a_copy" => {
            let mut s = f.get_state();
            let mut copy = s;
            assert_eq!(f.free_state(&mut s), FMI2_OK);
            assert!(s.is_null());
            f.free_state(&mut copy)
        }
        "set_a_freed_state" => {
            let mut s = f.get_state();
            let copy = s;
            assert_eq!(f.free_state(&mut s), FMI2_OK);
            f.set_state(copy)
        }
        "set_a_foreign_pointer" => {
            let mut junk = vec![0xa5u8; 4096];
            f.set_state(junk.as_mut_ptr() as Fmi2FmuState)
        }
        "free_a_foreign_pointer" => {
            let mut junk = vec![0xa5u8; 4096];
            let mut p = junk.as_mut_ptr() as Fmi2FmuState;
            f.free_state(&mut p)
        }
        _ => panic!("unknown case {case}"),
    }
}

#[test]
fn stale_and_foreign_state_pointers_are_errors() {
    const TEST: &str = "stale_and_foreign_state_pointers_are_errors";
    if let Ok(case) = std::env::var(CHILD_CASE) {
        let s = stale_state_case(&case);
        println!("RESULT {case} {}", status_name(s));
        return;
    }
    for case in [
        "free_twice_through_a_copy",
        "set_a_freed_state",
        "set_a_foreign_pointer",
        "free_a_foreign_pointer",
    ] {
        let c = run_child(TEST, case, LIMIT_KIB, Duration::from_secs(60));
        assert_child_result(&c, case, "fmi2Error");
        assert!(
            c.stdout.contains("is not a live state of this FMU"),
            "{case}: no log line\n{}",
            c.stdout
        );
    }
}

/// Scene files that are not scenes: a FIFO (blocks a reader), /dev/zero (endless), a file
/// beyond the size cap, a system file.
fn scene_file_case(case: &str) -> Fmi2Status {
    let dir = tempfile::tempdir().unwrap();
    let uri = format!("file://{}", dir.path().display());
    let f = Fmu::with_resources(case, Some(&uri));
    let scene = match case {
        "fifo" => {
            let p = dir.path().join("fifo.toml");
            let ok = Command::new("mkfifo").arg(&p).status().unwrap().success();
            assert!(ok, "mkfifo");
            "fifo.toml".to_string()
        }
        "dev_zero" => "/dev/zero".to_string(),
        "too_large" => {
            let mut text = String::from("[tank]\n");
            while text.len() <= 2 << 20 {
                text.push_str("# a long comment line that pads the scene file beyond the cap\n");
            }
            std::fs::write(dir.path().join("big.toml"), text).unwrap();
            "big.toml".to_string()
        }
        "etc_passwd" => "../../../../../../../../etc/passwd".to_string(),
        "long_line" => {
            let line = "x".repeat(10_000);
            std::fs::write(
                dir.path().join("long.toml"),
                format!("{line}\nsecond line\n"),
            )
            .unwrap();
            "long.toml".to_string()
        }
        _ => panic!("unknown case {case}"),
    };
    let s = f.init(&COARSE, Some(&scene));
    println!("log of {case}:\n{}", f.text());
    let needle = match case {
        "fifo" | "dev_zero" => "not a regular file",
        "too_large" => "more than the bound of 1048576 bytes",
        _ => "line 1, column",
    };
    assert!(f.text().contains(needle), "no '{needle}' in the log");
    if case == "long_line" {
        assert!(
            !f.text().contains(&"x".repeat(81)),
            "more than 80 characters quoted"
        );
        assert!(!f.text().contains("second line"), "a second line quoted");
    }
    if case == "etc_passwd" {
        let passwd = std::fs::read_to_string("/etc/passwd").unwrap();
        let quoted = passwd
            .lines()
            .filter(|l| !l.is_empty() && f.text().contains(l))
            .count();
        assert!(quoted <= 1, "{quoted} lines of /etc/passwd in the log");
    }
    s
}

#[test]
fn scene_files_that_are_not_scenes_are_refused_quickly() {
    const TEST: &str = "scene_files_that_are_not_scenes_are_refused_quickly";
    if let Ok(case) = std::env::var(CHILD_CASE) {
        let s = scene_file_case(&case);
        println!("RESULT {case} {}", status_name(s));
        return;
    }
    for case in ["fifo", "dev_zero", "too_large", "etc_passwd", "long_line"] {
        let c = run_child(TEST, case, LIMIT_KIB, Duration::from_secs(30));
        assert_child_result(&c, case, "fmi2Error");
    }
}

/// Corruptions sealed with a valid checksum (what a bug, not a disk, could produce): each is
/// refused with fmi2Error or restores and steps; none gives fmi2Fatal (a panic) or a crash.
#[test]
fn sealed_corruptions_are_refused_or_stepped_never_fatal() {
    let a = stepped("a");
    let st = a.get_state();
    let blob = a.serialize(st);
    let (x0, n) = positions(&blob);
    let b = stepped("b");
    let mut rng = Rng(0x0ddd_a7a0);
    let mut outcomes = Vec::new();
    for k in 0..100 {
        let mut bad = blob.clone();
        if k < 40 {
            // an exponent bit of a position (x, z, x*, z*, x_c or z_c of a particle)
            let array = [0, 1, 5, 6, 7, 8][rng.below(6)];
            let bit = 52 + rng.below(11);
            bad[x0 + 8 * (array * n + rng.below(n)) + bit / 8] ^= 1 << (bit % 8);
        } else {
            // any byte before the checksum
            let off = rng.below(blob.len() - 8);
            bad[off] ^= 1 + rng.below(255) as u8;
        }
        reseal(&mut bad);
        let r = try_corrupted(&b, &bad);
        assert!(
            ![r.0, r.1, r.2].contains(&FMI2_FATAL),
            "corruption {k}: statuses {r:?}\n{}",
            b.text()
        );
        outcomes.push(r);
    }
    let refused = outcomes
        .iter()
        .filter(|r| r.0 == FMI2_ERROR || r.1 == FMI2_ERROR)
        .count();
    println!("{refused} of 100 sealed corruptions refused, the others restored and stepped");
    assert!(refused > 0);
}
