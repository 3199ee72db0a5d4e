//! The library inside the FMU is fit to ship: no debug information, and (portable build) no glibc
//! symbol newer than the floor it is linked against, so it loads on older Linux distributions.

use tld_package::elf::ElfInfo;
use tld_package::library::{portable_available, GLIBC_FLOOR};

mod fmu_support;

fn shipped() -> ElfInfo {
    let bytes = fmu_support::fmu_entry("binaries/linux64/TunedLiquidDamper.so");
    tld_package::elf::inspect(&bytes).expect("the shipped library is an ELF64 file")
}

#[test]
fn shipped_library_has_no_debug_info() {
    let elf = shipped();
    assert!(
        elf.sections.iter().any(|s| s == ".text"),
        "{:?}",
        elf.sections
    );
    assert!(
        elf.debug_sections().is_empty(),
        "debug sections shipped: {:?}",
        elf.debug_sections()
    );
}

/// Enforced wherever the portable build is possible (cargo-zigbuild found, as in `./test.sh`) or
/// demanded (`TLD_FMU_BUILD=portable`); elsewhere the FMU is a native build and this says so.
#[test]
fn shipped_library_needs_at_most_the_glibc_floor() {
    let elf = shipped();
    let needed = elf
        .max_glibc()
        .expect("the library uses versioned glibc symbols");
    let demanded = std::env::var("TLD_FMU_BUILD").is_ok_and(|m| m == "portable");
    if !(portable_available() || demanded) {
        eprintln!(
            "native build (cargo-zigbuild not found): needs glibc {}.{}; the floor {}.{} is not checked",
            needed.0, needed.1, GLIBC_FLOOR.0, GLIBC_FLOOR.1
        );
        return;
    }
    let too_new: Vec<&str> = elf
        .needed_versions
        .iter()
        .filter(|(_, v)| tld_package::elf::parse_glibc(v).is_some_and(|g| g > GLIBC_FLOOR))
        .map(|(_, v)| v.as_str())
        .collect();
    assert!(
        too_new.is_empty(),
        "the shipped library needs glibc {needed:?} > floor {GLIBC_FLOOR:?}: {too_new:?}"
    );
}
