//! The `tld-package` binary: usage, and bad settings refused with a message naming them before
//! anything is built.

use std::process::Command;

fn tld_package() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tld-package"))
}

#[test]
fn help_names_the_options_and_settings() {
    let out = tld_package().arg("--help").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for word in [
        "--update-model-description",
        "TLD_FMU_BUILD",
        "SOURCE_DATE_EPOCH",
        "glibc 2.17",
    ] {
        assert!(text.contains(word), "{word} missing from:\n{text}");
    }
}

#[test]
fn unknown_option_is_refused() {
    let out = tld_package().arg("--bogus").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--bogus"));
}

#[test]
fn bad_settings_are_refused_before_building() {
    let dir = tempfile::tempdir().unwrap();
    for (var, value) in [
        ("TLD_FMU_BUILD", "fast"),
        ("SOURCE_DATE_EPOCH", "yesterday"),
    ] {
        let out = tld_package()
            .arg(dir.path())
            .env(var, value)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{var}={value}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(var) && err.contains(value), "{var}: {err}");
        assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
    }
}
