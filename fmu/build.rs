//! Link the cdylib with `-z nodelete`: hosts (FMPy's freeInstance) dlclose the library, but the
//! solver's rayon worker threads outlive an instance; unmapping their code would crash the host.

fn main() {
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if os == "linux" {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
