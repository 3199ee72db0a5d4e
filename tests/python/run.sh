#!/usr/bin/env bash
# Python tests: creates .venv with tests/python/requirements.txt, packages the FMU, runs pytest.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ ! -f tests/python/requirements.txt ]; then echo "no python tests yet"; exit 0; fi
