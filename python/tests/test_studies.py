"""The CLI's studies from Python, with Python and Rust laws mixed: the same numbers on 1 and
2 threads (Python laws serialised on the GIL, each case its own fresh law), and the JSON
documents the CLI prints."""

import json
import subprocess

import numpy as np
import pytest

import computed_torque  # examples/python/computed_torque.py
import cosim


@pytest.fixture(scope="module")
def law():
    return computed_torque.register()


def test_sweep_mixes_python_and_rust_laws_identically_on_1_and_2_threads(law, tmp_path):
    vary = [f"controller={law},paper", "payload=0:1:2"]
    one = cosim.sweep("scenarios/paper.json", vary=vary, threads=1, out=tmp_path / "t1")
    two = cosim.sweep("scenarios/paper.json", vary=vary, threads=2, out=tmp_path / "t2")
    assert len(one.rows) == 4 and all(r["status"] == "ok" for r in one.rows)
    # Bit for bit: every case builds its own law and runs the same ticks whichever thread
    # runs it.
    assert one.rows == two.rows
    t = one.table()
    # The Python law (computed torque, Kp⁻¹ Λ⁻¹ compliance) and the paper's both hold the
    # steady state without payload; 1 kg of unmeasured payload shows in both.
    assert np.all(t["metrics.steady_state_error"][[0, 2]] < 1e-6)
    assert np.all(t["metrics.steady_state_error"][[1, 3]] > 1e-4)
    assert (tmp_path / "t1" / "report.html").exists()


def test_compare_ranks_a_python_law_beside_the_shipped_ones(law):
    kw = dict(controllers=[law, "paper", "pd-gravity"], params=["payload"], samples=4, duration=2.0)
    one = cosim.compare("scenarios/paper.json", threads=1, **kw)
    two = cosim.compare("scenarios/paper.json", threads=2, **kw)
    assert one == two
    names = [e["controller"] for e in one["entries"]]
    assert sorted(names) == sorted([law, "paper", "pd-gravity"])
    ct = next(e for e in one["entries"] if e["controller"] == law)
    m = ct["margins"][0]
    assert m["param"] == "payload" and m["status"] == "measured"
    # Computed torque's steady-state error under a payload m is Kp⁻¹ Λ̂⁻¹ m g: about 0.96 mm
    # per kg here (docs/guide.md, "Your own controller": 0.48 mm for 0.5 kg), so the 1 mm tolerance
    # is crossed near 1.05 kg.
    assert 0.9 < m["up"]["outcome"]["estimate"] < 1.2


def test_margin_of_a_python_law(law):
    r = cosim.margin("scenarios/paper.json", param={"payload": (0.0, 4.0)}, controller=law, duration=2.0)
    (m,) = r["margins"]
    assert m["param"] == "payload"
    (up,) = m["sides"]
    assert up["direction"] == "up" and up["outcome"]["kind"] == "boundary"
    assert 0.9 < up["outcome"]["estimate"] < 1.2


def test_verify_and_inspect_return_the_cli_documents(cli):
    v = cosim.verify("models/planar3.xml", states=20)
    p = subprocess.run([cli, "verify", "--states", "20", "--json"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert v == json.loads(p.stdout)
    q, qd = [1.022148, 1.609267, -2.631415], [0.1, 0.0, 0.0]
    i = cosim.inspect("models/planar3.xml", q=q, qd=qd)
    p = subprocess.run(
        [cli, "inspect", "--q", ",".join(map(str, q)), "--qd", ",".join(map(str, qd)), "--json"],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    assert i == json.loads(p.stdout)


def test_a_python_law_runs_the_benchmark_and_the_paper_row_matches_the_committed_results(law, tmp_path):
    # One margin search and five cases per row on the Table I arm: the NumPy law beside the
    # paper's, written as `cosim benchmark run` writes them.
    only = ["planar3/plant/payload"]
    b = cosim.benchmark("benchmarks/v1", controllers=[law, "paper"], out=tmp_path / "b", threads=2, only=only)
    rows = sorted(e["row"] for e in b["entries"])
    assert rows == sorted([law, "paper"])
    assert (tmp_path / "b" / "leaderboard.md").exists()
    # The paper row's units equal the committed results' (benchmarks/v1/results, made by the
    # CLI) exactly: the same runs whichever front end starts them.
    committed = {}
    for line in open("benchmarks/v1/results/results.jsonl"):
        u = json.loads(line)
        committed[(u["unit"], u["row"])] = u
    ours = [json.loads(l) for l in open(tmp_path / "b" / "results.jsonl")]
    paper = [u for u in ours if u["row"] == "paper"]
    assert len(paper) == 6
    for u in paper:
        assert u == committed[(u["unit"], "paper")], u["unit"]
    # The computed-torque law's payload margin: Kp⁻¹ Λ̂⁻¹ m g crosses 1 mm near 1.05 kg
    # (test_compare_ranks_a_python_law_beside_the_shipped_ones).
    (m,) = [u["margin"] for u in ours if u["row"] == law and u["unit"].startswith("margin:")]
    assert m["status"] == "measured" and m["holds"] < 1.2 and m["fails"] > 0.9
    # A law object, not a registered name, is refused as by every study.
    with pytest.raises(cosim.ControllerError):
        cosim.benchmark("benchmarks/v1", controllers=[computed_torque.ComputedTorque], out=tmp_path / "c", only=only)
