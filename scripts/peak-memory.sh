#!/usr/bin/env bash
# Peak resident memory of a long `cosim run` from the command line: the paper scenario with
# Euler for TICKS control ticks (default 2e6), no figures, analysis off, the CSV written (about
# 820 B per tick on disk, in a temporary directory removed afterwards).
#   bash scripts/peak-memory.sh [TICKS]
# Needs GNU time (/usr/bin/time, Debian package `time`). COSIM=path/to/cosim measures another build.
set -euo pipefail
cd "$(dirname "$0")/.."
ticks=${1:-2000000}
[ -x /usr/bin/time ] || { echo "peak-memory: needs /usr/bin/time (apt-get install time)" >&2; exit 1; }
cargo build --release --bin cosim >/dev/null 2>&1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
duration=$(awk -v t="$ticks" 'BEGIN { printf "%.3f", t / 1000 }')
cat > "$tmp/long.json" <<JSON
{
  "description": "paper.json with Euler for $ticks ticks, analysis off (scripts/peak-memory.sh)",
  "plant": { "model": "$PWD/models/planar3.xml", "tip_site": "tip" },
  "controller_model": "table1",
  "initial": { "tip": [0.4, 2.0], "elbow": "positive", "distal_angles": [0.0] },
  "controller": { "target": { "md": 0.1, "cd": 10, "gd": 200 }, "kp_ctrl": 100, "kv": 344, "kq": 100, "x0": [0.4, 2.0] },
  "forces": [ { "at": "tip", "profile": { "kind": "constant", "value": [20, 10], "rise": 0.05 } } ],
  "duration": $duration,
  "physics_dt": 0.001,
  "integrator": "euler",
  "analysis": { "realized_impedance": false, "null_space_audit": false }
}
JSON
/usr/bin/time -v "${COSIM:-target/release/cosim}" run --scenario "$tmp/long.json" --out "$tmp/out" --no-figures \
  >"$tmp/stdout" 2>"$tmp/time" || { cat "$tmp/stdout" "$tmp/time" >&2; exit 1; }
rows=$(($(wc -l < "$tmp/out/timeseries.csv") - 1))
peak=$(awk -F': ' '/Maximum resident set size/ { print $2 }' "$tmp/time")
wall=$(awk -F': ' '/Elapsed \(wall clock\)/ { print $2 }' "$tmp/time")
echo "ticks $ticks, CSV rows $rows, peak resident $((peak / 1024)) MB, wall $wall"
