#!/usr/bin/env bash
# Installs the Debian 12 packages the harness builds against, only when they are missing:
#   libmujoco-dev  MuJoCo 2.2.2 headers and libmujoco.so (the physics engine)
#   libclang-dev   libclang, which bindgen uses to read those headers at build time
#   python3-venv   venv for the Python package's environment (.venv, scripts/python-env.sh)
# With --browser also Debian's chromium, which tests/outputs/report_browser.rs renders report.html in
# (the test is skipped where it is absent; .ci/run installs it).
# Runs apt-get directly as root, through sudo otherwise. Then builds the Python package into
# .venv (scripts/python-env.sh: maturin, NumPy and pytest from PyPI).
set -euo pipefail

packages=(libmujoco-dev libclang-dev python3-venv)
if [ "${1:-}" = "--browser" ]; then
  packages+=(chromium)
fi

installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'; }
missing=()
for pkg in "${packages[@]}"; do
  installed "$pkg" || missing+=("$pkg")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: ${packages[*]} already installed"
  exec bash "$(dirname "$0")/python-env.sh"
fi

as_root=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root (or sudo) to install ${missing[*]}" >&2; exit 1; }
  as_root=(sudo)
fi
echo "install-deps: installing ${missing[*]}"
"${as_root[@]}" apt-get update
DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
exec bash "$(dirname "$0")/python-env.sh"
