"""examples/python/ runs: the demo script (its notebook's code, with a small sample), and the
benchmark's set-up (its numbers are printed, not asserted: speed belongs in a benchmark)."""

import ast
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "python"


def test_the_demo_script_ranks_the_numpy_law_with_the_shipped_ones():
    p = subprocess.run(
        [sys.executable, str(EXAMPLES / "paper_demo.py"), "--samples", "4", "--duration", "2"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert p.returncode == 0, p.stderr
    out = p.stdout
    assert "numpy-computed-torque    completed" in out
    ranked = [l.split()[1] for l in out.splitlines() if l.strip()[:2] in ("1.", "2.", "3.", "4.")]
    assert sorted(ranked) == sorted(["numpy-computed-torque", "paper", "osc-impedance", "jt-impedance"])


def test_the_notebook_is_valid_and_its_code_parses():
    nb = json.loads((EXAMPLES / "paper_demo.ipynb").read_text())
    assert nb["nbformat"] == 4
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert len(code) >= 4
    for c in code:
        # IPython magics are not Python.
        src = "".join(l for l in c["source"] if not l.lstrip().startswith("%"))
        ast.parse(src)


def test_the_benchmark_replays_the_rust_trajectory():
    p = subprocess.run(
        [sys.executable, str(EXAMPLES / "benchmark.py"), "--reps", "1"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert p.returncode == 0, p.stderr
    assert "trajectories of the Rust law and the Python replay equal: True" in p.stdout
    assert "per-tick cost of a Python law beyond its own work" in p.stdout
