#!/usr/bin/env bash
# Every test of the project: Rust (release mode: physics tests need the speed) and Python (FMPy).
set -euo pipefail
cd "$(dirname "$0")"
echo "== Rust tests (release) =="
cargo test --release --workspace 2>&1
echo "== Python tests (FMPy) =="
bash tests/python/run.sh
