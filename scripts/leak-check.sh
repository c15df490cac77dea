#!/usr/bin/env bash
# Memory and FFI safety: runs the release binary under valgrind memcheck on
#   1. a short co-simulation (scenarios/paper.json cut to 0.5 s, no figures),
#   2. `cosim verify --states 5` (every wrapper entry point verify uses, a 2 s trajectory),
#   3. a small sweep on two worker threads (two cases of the short scenario),
# and fails unless every run reports zero definite leaks and zero memcheck errors (invalid
# reads/writes, uses of uninitialised values, bad frees). "Still reachable" blocks (MuJoCo's and
# the Rust runtime's process-lifetime allocations) and "possibly lost" ones are reported but do
# not fail the check. Nothing is suppressed.
#
# Installs valgrind with apt-get when it is missing (as root, or through sudo), like
# scripts/install-deps.sh. Honours CARGO_TARGET_DIR.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v valgrind >/dev/null; then
  as_root=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "leak-check: need root (or sudo) to install valgrind" >&2; exit 1; }
    as_root=(sudo)
  fi
  echo "leak-check: installing valgrind"
  "${as_root[@]}" apt-get update
  DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y --no-install-recommends valgrind
fi

cargo build --release --bin cosim
bin="${CARGO_TARGET_DIR:-target}/release/cosim"

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# The paper scenario with a 0.5 s duration and the model path made absolute.
sed -e 's/"duration": *[0-9.]*/"duration": 0.5/' \
    -e "s|\"\\.\\./models/planar3.xml\"|\"$PWD/models/planar3.xml\"|" \
    scenarios/paper.json > "$tmp/short.json"
grep -q '"duration": 0.5' "$tmp/short.json" && grep -q "$PWD/models/planar3.xml" "$tmp/short.json" \
  || { echo "leak-check: could not shorten scenarios/paper.json" >&2; exit 1; }

status=0
check() {
  local name="$1"; shift
  local log="$tmp/$name.log"
  echo "== $name: cosim $*"
  # --error-exitcode: any memcheck error or definite leak makes valgrind exit 1 (the runs
  # themselves complete and exit 0).
  if valgrind --leak-check=full --errors-for-leak-kinds=definite --error-exitcode=1 \
      --log-file="$log" "$bin" "$@" > "$tmp/$name.out" 2>&1; then
    echo "   ok"
  else
    echo "   FAILED (exit $?); valgrind log follows" >&2
    cat "$log" >&2
    tail -5 "$tmp/$name.out" >&2
    status=1
  fi
  grep -E "ERROR SUMMARY|definitely lost|indirectly lost|possibly lost|still reachable|All heap blocks were freed" "$log" \
    | sed -e 's/^==[0-9]*== */   /'
}

check run run --scenario "$tmp/short.json" --out "$tmp/run" --no-figures
check verify verify --model models/planar3.xml --states 5
check sweep sweep --scenario "$tmp/short.json" --vary payload=0:1:2 --threads 2 --out "$tmp/sweep"

if [ "$status" -eq 0 ]; then
  echo "leak-check: no definite leaks, no memcheck errors"
fi
exit "$status"
