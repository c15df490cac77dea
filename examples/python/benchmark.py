"""Prints what a Python law costs per tick beyond its own work, and a Rust law run from Python
against the same run from the CLI.

    .venv/bin/python examples/python/benchmark.py [--reps 5]

1. Python-law overhead. The Rust `pd-gravity` law runs scenarios/paper.json (12 s, 12001
   ticks; without the analysis probes) in memory; a Python law then replays its commanded torques tick by tick, so the plant
   takes exactly the same steps (checked: the trajectories are equal bit for bit). The
   difference of the two run times per tick, less the replay's own Python work (its tick()
   called in a plain Python loop), is what the bridge costs: taking the GIL, building `s` (it and its
   four NumPy arrays refilled in place when the law kept none, python/src/arrays.rs), the call,
   reading tau back. It is a slight underestimate, by the Rust
   law's own tick (a gravity vector and two 3 x 3 products).
2. A Rust law from Python and from the CLI: `cosim.run(..., out=DIR)` against
   `cosim run --out DIR` (a fresh process each time) on the paper scenario without figures,
   and `cosim.run` in memory. The minimum of --reps interleaved repetitions of each.
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import cosim

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENARIO = "scenarios/paper.json"
# Without the analysis probes (extra runs after the main one), so a run is its 12001 ticks.
LOOP_ONLY = {"analysis.realized_impedance": False, "analysis.null_space_audit": False}


class Replay:
    """Returns the torques of an earlier run, one per tick."""

    def __init__(self, taus):
        self.taus = taus

    def start(self, q, qd):
        self.k = 0

    def tick(self, s):
        tau = self.taus[self.k]
        self.k += 1
        return tau


class S:
    """What the replay's own cost is measured with (it reads nothing of s)."""

    t = dt = 0.0


def best(f, reps):
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--cli", default=os.path.join(ROOT, "target", "release", "cosim"))
    a = ap.parse_args()
    os.chdir(ROOT)

    rust = cosim.run(SCENARIO, controller="pd-gravity", overrides=LOOP_ONLY)
    ticks = len(rust.series["t"])
    taus = [np.array([rust.series[f"tau{i}"][k] for i in (1, 2, 3)]) for k in range(ticks)]
    replay = cosim.run(SCENARIO, controller=Replay(taus), overrides=LOOP_ONLY)
    same = all(np.array_equal(rust.series[c], replay.series[c]) for c in ("q1", "q2", "q3", "qd1", "qd2", "qd3"))
    t_rust, t_py = [], []
    for _ in range(a.reps):
        t_rust.append(best(lambda: cosim.run(SCENARIO, controller="pd-gravity", overrides=LOOP_ONLY), 1)[0])
        t_py.append(best(lambda: cosim.run(SCENARIO, controller=Replay(taus), overrides=LOOP_ONLY), 1)[0])
    law = Replay(taus)
    s = S()

    def own():
        law.start(None, None)
        for _ in range(ticks):
            law.tick(s)

    t_own, _ = best(own, a.reps)
    per = lambda t: 1e6 * t / ticks
    print(f"scenario {SCENARIO}: {ticks} ticks, MuJoCo {cosim.MUJOCO_VERSION}")
    print(f"  trajectories of the Rust law and the Python replay equal: {same}")
    print(f"  Rust pd-gravity run (in memory)          {min(t_rust):.4f} s  {per(min(t_rust)):.3f} us/tick")
    print(f"  Python replay law run (in memory)        {min(t_py):.4f} s  {per(min(t_py)):.3f} us/tick")
    print(f"  the replay's own tick() in a Python loop {t_own:.4f} s  {per(t_own):.3f} us/tick")
    print(f"  => per-tick cost of a Python law beyond its own work: {per(min(t_py) - min(t_rust) - t_own):.3f} us (goal <= 1 us)")

    if not os.path.exists(a.cli):
        print(f"  (no {a.cli}: build it with cargo build --release to compare with the CLI)")
        return
    with tempfile.TemporaryDirectory() as d:
        t_cli, t_lib, t_mem = [], [], []
        for _ in range(a.reps):
            t = time.perf_counter()
            subprocess.run([a.cli, "run", "--scenario", SCENARIO, "--no-figures", "--out", os.path.join(d, "cli")], check=True, stdout=subprocess.DEVNULL)
            t_cli.append(time.perf_counter() - t)
            t_lib.append(best(lambda: cosim.run(SCENARIO, figures=False, out=os.path.join(d, "py")), 1)[0])
            t_mem.append(best(lambda: cosim.run(SCENARIO), 1)[0])
    print(f"paper law, {SCENARIO}, no figures (min of {a.reps}):")
    print(f"  cosim run --out DIR (CLI process)        {min(t_cli):.4f} s")
    print(f"  cosim.run(out=DIR) from Python           {min(t_lib):.4f} s")
    print(f"  cosim.run() in memory from Python        {min(t_mem):.4f} s")


if __name__ == "__main__":
    sys.exit(main())
