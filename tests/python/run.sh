#!/usr/bin/env bash
# Python tests of the FMU: sets up .venv (tools/env.sh) with tests/python/requirements.txt and the
# study package (pip install ./python), runs pytest on tests/python with the FMU $TLD_FMU
# (./test.sh packages it; when unset, packaged here into target/fmu).
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ ! -f tests/python/requirements.txt ]; then echo "no python tests yet"; exit 0; fi
source tools/env.sh
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
.venv/bin/python -m pip install --quiet --disable-pip-version-check ./python
if [ -z "${TLD_FMU:-}" ]; then
  echo "packaging the FMU"
  fmu_dir="${CARGO_TARGET_DIR:-target}/fmu"
  cargo run --release --quiet -p tld-package -- "$fmu_dir"
  TLD_FMU="$(cd "$fmu_dir" && pwd)/TunedLiquidDamper.fmu"
  export TLD_FMU
fi
set +e
.venv/bin/python -m pytest -q -p no:cacheprovider tests/python "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "error: pytest collected no tests in tests/python" >&2
  exit 1
fi
exit "$rc"
