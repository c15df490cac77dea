#!/usr/bin/env bash
# The Python package's tests (the second half of the README's test command): rebuilds the
# extension into .venv from this checkout (a no-op link when nothing changed) and runs pytest
# on python/tests. Fails, never skips, when the environment is missing: run
# `bash scripts/install-deps.sh` (or `bash scripts/python-env.sh`) first.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv/bin/python ] || [ ! -x .venv/bin/maturin ]; then
  echo "test-python: no Python environment in .venv; run 'bash scripts/install-deps.sh' (or 'bash scripts/python-env.sh') first" >&2
  exit 1
fi
.venv/bin/maturin develop --release --quiet
exec .venv/bin/python -m pytest python/tests -q "$@"
