#!/usr/bin/env bash
# The Python package's tests (the second half of the README's test command): rebuilds the
# extension into .venv from this checkout (a no-op link when nothing changed) and runs pytest
# on python/tests, then builds the wheel and runs it in a fresh environment (scripts/build-wheel.sh,
# scripts/test-wheel.sh). Fails, never skips, when the environment is missing: run
# `bash scripts/install-deps.sh` (or `bash scripts/python-env.sh`) first.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv/bin/python ] || [ ! -x .venv/bin/maturin ]; then
  echo "test-python: no Python environment in .venv; run 'bash scripts/install-deps.sh' (or 'bash scripts/python-env.sh') first" >&2
  exit 1
fi
.venv/bin/maturin develop --release --quiet
.venv/bin/python -m pytest python/tests -q "$@"
# The wheel users install elsewhere: built with libmujoco and its libraries bundled, installed
# into a fresh environment outside the repository, run on the paper scenario with every MuJoCo
# library loaded from the wheel (about 30 s). Skipped when pytest was given a selection.
if [ $# -eq 0 ]; then
  bash scripts/build-wheel.sh
  bash scripts/test-wheel.sh
fi
