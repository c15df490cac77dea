"""cosim.run against `cosim run`: the same summary and the same time series, bit for bit."""

import csv
import json
import subprocess

import numpy as np
import pytest

import cosim


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


def cli_run(cli, out, *args):
    p = subprocess.run(
        [cli, "run", "--scenario", "scenarios/paper.json", "--out", str(out), "--no-figures", *args],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    with open(out / "summary.json") as f:
        return json.load(f)


def test_paper_summary_and_series_equal_the_cli(cli, tmp_path):
    expected = cli_run(cli, tmp_path)
    r = cosim.run("scenarios/paper.json")
    assert r.status == "completed"
    assert r.out is None
    # The whole document, not only the metrics: every float parsed from the same shortest
    # round-trip text, so == is bit for bit.
    assert r.summary["metrics"] == expected["metrics"]
    assert r.summary == expected
    header, data = read_csv(tmp_path / "timeseries.csv")
    assert list(r.series) == header
    assert len(r.series["t"]) == data.shape[0] == 12001  # 12 s at 1 kHz and the final state
    for i, name in enumerate(header):
        assert r.series[name].dtype == np.float64
        # Bit for bit: the CSV holds shortest round-trip decimals, float() reads them exactly.
        assert np.array_equal(r.series[name], data[:, i]), name


def test_out_writes_what_the_cli_writes(cli, tmp_path):
    expected = cli_run(cli, tmp_path / "cli", "--plant", "analytic")
    r = cosim.run("scenarios/paper.json", plant="analytic", out=tmp_path / "py", figures=False)
    assert r.out == str(tmp_path / "py")
    on_disk = json.loads((tmp_path / "py" / "summary.json").read_text())
    assert r.summary == on_disk
    # A summary does not name its output directory: the whole document is the CLI's.
    assert on_disk == expected
    header, data = read_csv(tmp_path / "cli" / "timeseries.csv")
    assert list(r.series) == header
    assert all(np.array_equal(r.series[c], data[:, i]) for i, c in enumerate(header))
    assert sorted(p.name for p in (tmp_path / "py").iterdir() if not p.name.startswith(".")) == [
        "report.html",
        "summary.json",
        "timeseries.csv",
    ]


def test_overrides_are_applied_and_checked():
    r = cosim.run("scenarios/paper.json", overrides={"duration": 0.5, "controller.kq": 50}, plant="analytic")
    assert r.summary["reproduce"]["scenario"]["duration"] == 0.5
    assert r.summary["reproduce"]["scenario"]["controller"]["kq"] == 50
    assert len(r.series["t"]) == 501
    with pytest.raises(cosim.ScenarioError, match=r"scenarios/paper.json.*controller.*kp_wrong"):
        cosim.run("scenarios/paper.json", overrides={"controller.kp_wrong": 1.0})
    with pytest.raises(cosim.ScenarioError, match=r"overrides\['forces.7.at'\]: index 7 is past"):
        cosim.run("scenarios/paper.json", overrides={"forces.7.at": "tip"})


def test_variants_return_one_run_each():
    runs = cosim.run("scenarios/force-levels.json", plant="analytic", overrides={"duration": 0.2})
    assert isinstance(runs, cosim.Runs) and len(runs) > 1
    assert runs[runs[0].label] is runs[0]
    assert all(r.status == "completed" for r in runs)
