#!/usr/bin/env bash
# Installs the newest wheel from target/wheels (scripts/build-wheel.sh) into a fresh virtual
# environment outside the repository and runs the paper scenario with it, checking that
# MuJoCo and the libraries it links are loaded from the wheel's own cosim.libs/ (not from
# libmujoco-dev's /usr/lib) and that the metrics equal those of the CLI built from this
# checkout, bit for bit. Then, where the user may create mount namespaces (root, as CI runs),
# it runs the scenario again with libmujoco-dev's libraries hidden (/dev/null bound over each
# of them in a private mount namespace, `unshare -m`), as on a machine without libmujoco-dev.
# PYTHON picks the interpreter (default python3).
set -euo pipefail
cd "$(dirname "$0")/.."
wheel=$(ls -t target/wheels/cosim-*.whl 2>/dev/null | head -1 || true)
[ -n "$wheel" ] || { echo "test-wheel: no wheel in target/wheels; run 'bash scripts/build-wheel.sh' first" >&2; exit 1; }
[ -x target/release/cosim ] || cargo build --release --bin cosim
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"${PYTHON:-python3}" -m venv "$tmp/venv"
"$tmp/venv/bin/python" -m pip install --quiet --disable-pip-version-check "$wheel"
target/release/cosim run --scenario scenarios/paper.json --no-figures --out "$tmp/cli" > /dev/null
# -I: isolated mode, so neither the repository nor a user site directory is on sys.path.
"$tmp/venv/bin/python" -I - "$PWD" "$tmp/cli/summary.json" <<'PY'
import json, os, sys
root, cli_summary = sys.argv[1], sys.argv[2]
import cosim
assert "site-packages" in cosim.__file__, cosim.__file__
os.chdir(root)
r = cosim.run("scenarios/paper.json")
maps = open("/proc/self/maps").read()
mujoco = sorted({l.split()[-1] for l in maps.splitlines() if "libmujoco" in l})
assert mujoco and all("cosim.libs" in p for p in mujoco), mujoco
system = [l for l in maps.splitlines() if "/usr/lib/x86_64-linux-gnu/lib" in l and any(n in l for n in ("mujoco", "ccd", "lodepng", "qhull", "tinyxml2"))]
assert not system, system
with open(cli_summary) as f:
    expected = json.load(f)
assert r.status == "completed"
assert r.summary["metrics"] == expected["metrics"]
print(f"test-wheel: {os.path.basename(cosim.__file__)} from {os.path.dirname(cosim.__file__)}")
print(f"test-wheel: MuJoCo {cosim.MUJOCO_VERSION} loaded from {mujoco[0]}")
print(f"test-wheel: paper scenario {r.status}, metrics equal the CLI's bit for bit")
PY
# The same wheel with the system's MuJoCo and the libraries it links hidden.
libs=$(ls /usr/lib/x86_64-linux-gnu/lib{mujoco,ccd,lodepng,qhull_r,tinyxml2}.so* 2>/dev/null || true)
if [ -z "$libs" ]; then
  echo "test-wheel: no libmujoco-dev libraries on this machine to hide: the run above already had none"
elif unshare -m true 2>/dev/null; then
  unshare -m sh -euc '
    for f in $1; do [ -L "$f" ] || mount --bind /dev/null "$f"; done
    shift
    exec "$@"
  ' sh "$libs" "$tmp/venv/bin/python" -I - "$PWD" "$tmp/cli/summary.json" <<'PY'
import json, os, sys
root, cli_summary = sys.argv[1], sys.argv[2]
hidden = "/usr/lib/x86_64-linux-gnu/libmujoco.so.2.2.2"
assert not os.path.exists(hidden) or os.path.getsize(hidden) == 0, "libmujoco is not hidden"
import cosim
os.chdir(root)
r = cosim.run("scenarios/paper.json")
with open(cli_summary) as f:
    expected = json.load(f)
assert r.status == "completed"
assert r.summary["metrics"] == expected["metrics"]
print("test-wheel: with libmujoco-dev's libraries hidden (unshare -m): paper scenario completed, metrics equal the CLI's")
PY
else
  echo "test-wheel: cannot create a mount namespace here (unshare -m needs root): the check of the loaded libraries above stands in for a machine without libmujoco-dev"
fi
