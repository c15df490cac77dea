"""A NumPy law on the paper scenario, beside the shipped laws (the script behind
paper_demo.ipynb; python/tests/test_examples.py runs it).

    .venv/bin/python examples/python/paper_demo.py [--samples N] [--figure tracking.png]

1. Registers computed_torque.ComputedTorque (task-space computed torque written against
   cosim.controller_model) as `numpy-computed-torque`.
2. Runs scenarios/paper.json with it and with the shipped laws, and prints each one's
   tracking of the target impedance (RMS |e|, the steady-state error against Gd⁻¹ f).
3. Ranks them with cosim.compare on the payload margin and a small Monte-Carlo sample.
4. With matplotlib installed, draws |e| = |x − x_imp| of every law over time.
"""

import argparse
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import computed_torque  # noqa: E402

import cosim  # noqa: E402

SCENARIO = "scenarios/paper.json"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=20, help="Monte-Carlo cases per law in the comparison")
    ap.add_argument("--duration", type=float, default=None, help="simulated time of each comparison run (s)")
    ap.add_argument("--figure", default=None, help="write the |e| figure here (needs matplotlib)")
    a = ap.parse_args()
    os.chdir(os.path.dirname(os.path.dirname(HERE)))

    mine = computed_torque.register()
    laws = [mine, "paper", "osc-impedance", "jt-impedance"]
    runs = {law: cosim.run(SCENARIO, controller=law) for law in laws}
    print(f"{'law':<24} {'status':<10} {'RMS |e| (m)':>12} {'steady-state rel. error':>24}")
    for law, r in runs.items():
        ss = r.metrics.get("steady_state") or {}
        print(f"{law:<24} {r.status:<10} {r.metrics['rms_e']:>12.3e} {ss.get('relative_error', float('nan')):>24.3e}")

    board = cosim.compare(SCENARIO, controllers=laws, params=["payload"], samples=a.samples, duration=a.duration)
    print("\nleaderboard (rank; payload margin on the steady-state criterion; Monte-Carlo success k/n):")
    for e in sorted(board["entries"], key=lambda e: e["rank"]):
        up = e["margins"][0].get("up") or {}
        margin = up.get("outcome", {}).get("estimate")
        shown = "fails at nominal" if margin is None else f"{margin:.3f} kg"
        ok = e["success"]
        print(f"  {e['rank']}. {e['controller']:<24} payload margin {shown:<18} success {ok['k']}/{ok['n']}")

    if a.figure:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("(matplotlib is not installed: no figure)")
            return 0
        fig, ax = plt.subplots(figsize=(8, 4))
        for law, r in runs.items():
            s = r.series
            ax.semilogy(s["t"], np.hypot(s["e_x"], s["e_y"]) + 1e-16, label=law)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("|e| = |x − x_imp| (m)")
        ax.legend()
        fig.savefig(a.figure, dpi=100)
        print(f"wrote {a.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
