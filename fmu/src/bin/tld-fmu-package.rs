//! `tld-fmu-package [OUT_DIR] [--lib PATH]`: write `OUT_DIR/TunedLiquidDamper.fmu` (default
//! `target/fmu`). Without `--lib` the shared library is built first with
//! `cargo build --release -p tld-fmu --lib` ([`TunedLiquidDamper::package_fmu`]).
//! `--update-model-description` rewrites the checked-in files under `modelDescription/`.

use std::path::PathBuf;

fn main() {
    let mut out = TunedLiquidDamper::package::target_dir().join("fmu");
    let mut lib: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--lib" => lib = args.next().map(PathBuf::from),
            "--update-model-description" => {
                if let Err(e) = TunedLiquidDamper::package::write_checked_in_files() {
                    eprintln!("error: {e}");
                    std::process::exit(1);
                }
                println!("updated modelDescription/");
                return;
            }
            "-h" | "--help" => {
                println!("usage: tld-fmu-package [OUT_DIR] [--lib libTunedLiquidDamper.so] [--update-model-description]");
                return;
            }
            _ => out = PathBuf::from(a),
        }
    }
    let r = match lib {
        Some(l) => TunedLiquidDamper::package_fmu_with_library(&l, &out),
        None => TunedLiquidDamper::package_fmu(&out),
    };
    match r {
        Ok(p) => println!("wrote {}", p.display()),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
