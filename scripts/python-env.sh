#!/usr/bin/env bash
# Creates the Python environment of the package (docs/guide.md, "From Python"): a virtual environment in
# .venv/ at the repository root (git-ignored; Debian's python3 is externally managed, PEP 668)
# with maturin, NumPy and pytest from PyPI, and the package built into it from this checkout by
# `maturin develop --release` (python/cosim/ is used in place, the extension is rebuilt by
# scripts/test-python.sh before each test run). The extension is built in the repository's
# cargo target directory, beside the CLI's build.
# PYTHON picks the interpreter (default python3: Debian 12's /usr/bin/python3 on a fresh
# machine; any CPython >= 3.9 works).
set -euo pipefail
cd "$(dirname "$0")/.."
python="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  echo "python-env: creating .venv with $("$python" --version 2>&1) ($(command -v "$python"))"
  "$python" -m venv .venv || {
    echo "python-env: '$python -m venv' failed; on Debian install python3-venv (scripts/install-deps.sh does)" >&2
    exit 1
  }
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check "maturin>=1.7,<2" "numpy>=1.21" "pytest>=7"
.venv/bin/maturin develop --release --quiet
.venv/bin/python -c "import cosim; print('python-env: cosim imports from .venv (MuJoCo', cosim.MUJOCO_VERSION + ')')"
