# Sourced by ./test.sh and tests/python/run.sh: the project's own tool set-up, no root needed.
# Creates .venv (if missing or broken) with tools/requirements.txt (libclang, cargo-zigbuild, zig)
# and exports what the build needs:
#   LIBCLANG_PATH, BINDGEN_EXTRA_CLANG_ARGS  for the fmi-sys dev-dependency's bindgen (tests only;
#                                             the wheel has libclang.so but not clang's stddef.h:
#                                             the C compiler's include directory gives it)
#   PATH += .venv/bin                         cargo-zigbuild, and python3 -m ziglang as its zig
# Values already set in the environment are kept. Expects the working directory to be the root.
TLD_PYTHON="${PYTHON:-python3}"
if ! .venv/bin/python -c 'import sys' >/dev/null 2>&1; then
  echo "creating .venv with $("$TLD_PYTHON" --version 2>&1)"
  rm -rf .venv
  "$TLD_PYTHON" -m venv .venv
fi
# pip runs only when tools/requirements.txt changed since the last install.
if ! cmp -s tools/requirements.txt .venv/.tools-requirements.txt; then
  echo "installing tools/requirements.txt into .venv (libclang, cargo-zigbuild, zig)"
  .venv/bin/python -m pip install --quiet --disable-pip-version-check -r tools/requirements.txt
  cp tools/requirements.txt .venv/.tools-requirements.txt
fi
if [ -z "${LIBCLANG_PATH:-}" ]; then
  LIBCLANG_PATH="$(.venv/bin/python -c 'import clang, pathlib; print(pathlib.Path(clang.__file__).parent / "native")')"
  export LIBCLANG_PATH
fi
if [ -z "${BINDGEN_EXTRA_CLANG_ARGS:-}" ]; then
  BINDGEN_EXTRA_CLANG_ARGS="-I$("${CC:-cc}" -print-file-name=include)"
  export BINDGEN_EXTRA_CLANG_ARGS
fi
export PATH="$PWD/.venv/bin:$PATH"
