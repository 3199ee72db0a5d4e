//! `tld run` through the start cache (`TLD_START_CACHE`, docs/fmu.md#the-start-cache): the first
//! process settles the scene and keeps its settled liquid in the cache, the second starts from
//! the file and writes the same record to the bit; a damaged file is a warning, the scene
//! settles and the file is written again.

use std::path::Path;
use std::process::Command;

/// A small tank (0.37 m × 0.06 m at dp 10 mm) settled for 0.3 s and swayed for 0.1 s.
const SCENE: &str = r#"
[tank]
length = 0.37
depth = 0.06
height = 0.2

[numerics]
dp = 0.01
dt = 1e-3

[initial]
settle = 0.3

[probes]
x = [0.1, 0.9]

[excitation]
duration = 0.1
ax = { kind = "sine_displacement", x0 = 0.005, frequency = 1.2 }
"#;

/// `tld run` of `scene` into `out` with the start cache `cache`: its standard output.
fn run(scene: &Path, out: &Path, cache: &Path) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_tld"))
        .arg("run")
        .arg(scene)
        .arg("--out")
        .arg(out)
        .env("TLD_START_CACHE", cache)
        .output()
        .expect("tld runs");
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "tld run failed: {text}");
    text
}

#[test]
fn tld_run_keeps_the_settled_start_and_the_next_process_starts_from_it() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, cache) = (dir.path().join("scene.toml"), dir.path().join("cache"));
    std::fs::write(&scene, SCENE).unwrap();
    let first = run(&scene, &dir.path().join("a"), &cache);
    assert!(
        first.contains("kept the settled start in the start cache"),
        "{first}"
    );
    let files: Vec<_> = std::fs::read_dir(&cache).unwrap().collect();
    assert_eq!(files.len(), 1, "one stored start in the cache");
    let second = run(&scene, &dir.path().join("b"), &cache);
    assert!(
        second.contains("equilibrium start from the start cache"),
        "{second}"
    );
    let record = |d: &str| std::fs::read(dir.path().join(d).join("history.csv")).unwrap();
    assert_eq!(record("a"), record("b"), "the same record to the bit");

    let file = files[0].as_ref().unwrap().path();
    let mut bytes = std::fs::read(&file).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x55;
    std::fs::write(&file, &bytes).unwrap();
    let third = run(&scene, &dir.path().join("c"), &cache);
    assert!(
        third.contains("warning: stored start") && third.contains("kept the settled start"),
        "{third}"
    );
    assert_eq!(record("a"), record("c"), "settled again, the same record");
    let again = run(&scene, &dir.path().join("d"), &cache);
    assert!(
        again.contains("equilibrium start from the start cache"),
        "{again}"
    );
}
