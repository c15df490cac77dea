#!/usr/bin/env bash
# Installs the Debian 12 packages the harness builds against, only when they are missing:
#   libmujoco-dev  MuJoCo 2.2.2 headers and libmujoco.so (the physics engine)
#   libclang-dev   libclang, which bindgen uses to read those headers at build time
# Runs apt-get directly as root, through sudo otherwise.
set -euo pipefail

installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'; }
missing=()
for pkg in libmujoco-dev libclang-dev; do
  installed "$pkg" || missing+=("$pkg")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: libmujoco-dev and libclang-dev already installed"
  exit 0
fi

as_root=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root (or sudo) to install ${missing[*]}" >&2; exit 1; }
  as_root=(sudo)
fi
echo "install-deps: installing ${missing[*]}"
"${as_root[@]}" apt-get update
DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
