#!/usr/bin/env bash
# Installs the newest wheel from target/wheels (scripts/build-wheel.sh) into a fresh virtual
# environment outside the repository and runs the paper scenario with it, checking that
# MuJoCo and the libraries it links are loaded from the wheel's own cosim.libs/ (not from
# libmujoco-dev's /usr/lib) and that the metrics equal those of the CLI built from this
# checkout, bit for bit. PYTHON picks the interpreter (default python3).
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
