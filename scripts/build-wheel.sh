#!/usr/bin/env bash
# Builds the wheel users install elsewhere (docs/guide.md, "From Python"): `maturin build --release` with
# maturin's auditwheel repair, which copies libmujoco and the libraries it links (libccd,
# lodepng, qhull, tinyxml2) into the wheel's cosim.libs/ and points the extension at them, and
# with their Debian copyright files in cosim/licenses/. Tagged manylinux_2_35: glibc >= 2.35
# (Debian 12 has 2.36, Ubuntu 22.04 2.35). Writes target/wheels/; scripts/test-wheel.sh installs
# and runs it in a fresh environment. Needs .venv (scripts/python-env.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/maturin ] || { echo "build-wheel: no .venv; run 'bash scripts/install-deps.sh' first" >&2; exit 1; }
.venv/bin/python -m pip install --quiet --disable-pip-version-check patchelf
# The licences of what the wheel bundles: libmujoco and every library it links that is not part
# of the manylinux base (glibc, libstdc++, libgcc).
mujoco=$(dpkg -L libmujoco2.2.2 | grep -m1 'libmujoco\.so\.')
libs=("$mujoco")
while read -r lib; do libs+=("$lib"); done < <(ldd "$mujoco" | awk '$3 ~ /^\// {print $3}' \
  | grep -Ev '/(libc|libm|libstdc\+\+|libgcc_s|libpthread|libdl|librt|ld-linux[^/]*)\.so')
licenses=python/cosim/licenses
rm -rf "$licenses"
mkdir -p "$licenses"
for lib in "${libs[@]}"; do
  pkg=$(dpkg -S "$(readlink -f "$lib")" | head -1 | cut -d: -f1)
  cp "/usr/share/doc/$pkg/copyright" "$licenses/$pkg.copyright"
  echo "build-wheel: bundling $(basename "$lib") ($pkg), licence $licenses/$pkg.copyright"
done
# The repair patches the extension cargo built (target/release/deps/, hard-linked into
# target/maturin/) in place, to load the renamed bundled libraries. Remove it before (a patched
# one cannot be repaired again) and after (maturin develop would install it): cargo then links
# it afresh.
unpatch() { rm -f target/release/deps/lib_cosim.so target/maturin/lib_cosim.so; }
unpatch
trap unpatch EXIT
PATH="$PWD/.venv/bin:$PATH" .venv/bin/maturin build --release --auditwheel repair \
  --compatibility manylinux_2_35 --out target/wheels
