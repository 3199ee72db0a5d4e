#!/usr/bin/env bash
# Every test of the project, on a fresh machine too (no root): sets up .venv (tools/env.sh), packages
# the shipped FMU once (portable: glibc 2.17, no debug info), runs the Rust tests (release mode:
# physics tests need the speed) and the Python tests (FMPy), both on that FMU.
set -euo pipefail
cd "$(dirname "$0")"
echo "== set-up (.venv: libclang, cargo-zigbuild, zig) =="
source tools/env.sh
export TLD_FMU_BUILD=portable
echo "== building (release) =="
cargo test --release --workspace --no-run 2>&1
# The packager as the tests built it (a separate `cargo run -p tld-package` would resolve features
# for that package alone and rebuild the crates it shares with the tests).
target="${CARGO_TARGET_DIR:-target}"
echo "== packaging the FMU =="
"$target/release/tld-package" "$target/fmu"
TLD_FMU="$(cd "$target/fmu" && pwd)/TunedLiquidDamper.fmu"
export TLD_FMU
echo "== Rust tests (release) =="
cargo test --release --workspace 2>&1
echo "== Python tests (FMPy) =="
bash tests/python/run.sh
