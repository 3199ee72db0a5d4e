//! `tld-package [OUT_DIR]`: build the shipped library and write `OUT_DIR/TunedLiquidDamper.fmu`
//! (default `target/fmu`); `TLD_FMU_BUILD` = `auto` | `portable` | `native` chooses the build.
//! `tld-package --update-model-description` rewrites the checked-in files under
//! `modelDescription/`.

fn main() {
    let mut out = tld_package::default_out_dir();
    for a in std::env::args().skip(1) {
        match a.as_str() {
            "--update-model-description" => {
                if let Err(e) = tld_package::write_checked_in_files() {
                    eprintln!("error: {e}");
                    std::process::exit(1);
                }
                println!("updated modelDescription/");
                return;
            }
            "-h" | "--help" => {
                println!(
                    "usage: tld-package [OUT_DIR] | --update-model-description\n\
                     builds the shipped libTunedLiquidDamper.so (cargo profile `ship`, in <target>/fmu-build;\n\
                     portable, glibc 2.17, with cargo-zigbuild from PATH or .venv/bin) and writes OUT_DIR/TunedLiquidDamper.fmu\n\
                     (default target/fmu). TLD_FMU_BUILD=auto|portable|native; SOURCE_DATE_EPOCH sets generationDateAndTime."
                );
                return;
            }
            s if s.starts_with('-') => {
                eprintln!("error: unknown option {s} (see --help)");
                std::process::exit(2);
            }
            _ => out = a.into(),
        }
    }
    match tld_package::package_fmu(&out) {
        Ok(p) => println!("wrote {}", p.display()),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
