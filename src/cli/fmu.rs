//! `tld fmu`.

use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct FmuArgs {
    /// Output directory (default: target/fmu).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn main(a: FmuArgs) -> Result<(), String> {
    let out = a.out.unwrap_or_else(tld_package::default_out_dir);
    let path = tld_package::package_fmu(&out)?;
    println!("wrote {}", path.display());
    Ok(())
}
