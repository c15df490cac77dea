"""Python laws in the loop: a NumPy computed-torque law against the Rust one, a law's own log
channels, and a law that fails (an exception in tick stops the run with its traceback)."""

import csv
import json
import subprocess

import numpy as np
import pytest

import computed_torque  # examples/python/computed_torque.py
import cosim


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


def test_numpy_computed_torque_matches_the_rust_law(ct_cli, tmp_path):
    p = subprocess.run(
        [ct_cli, "run", "--controller", "computed-torque", "--out", str(tmp_path), "--no-figures"],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    header, rust = read_csv(tmp_path / "timeseries.csv")
    name = computed_torque.register()
    r = cosim.run("scenarios/paper.json", controller=name)
    assert r.status == "completed"
    # Same columns, the law's own ct_ex/ct_ey included (its channels() and record()).
    assert list(r.series) == header
    col = {c: rust[:, i] for i, c in enumerate(header)}
    # The two laws evaluate the same terms from the same model code, but NumPy's matrix
    # products and the Rust law's nalgebra expression round differently: measured on
    # scenarios/paper.json (12 s, 12001 ticks) max |Δτ| = 1.4e-12 N m against a peak |τ| of
    # 1935 N m (7e-16 relative, a few ulp), and the stable closed loop does not amplify it:
    # max |Δq| = 0, |Δq̇| = 1.1e-16 rad/s, |Δx| = 0. The bounds leave two orders of magnitude
    # of headroom above those measurements and are far below any modelling difference (the
    # shipped laws differ from computed torque by 1e-4 m in x).
    for c in header:
        if c.startswith(("q", "x", "y", "e_", "ct_")) or c in ("x", "y"):
            d = np.max(np.abs(r.series[c] - col[c]))
            assert d <= 1e-14 * max(1.0, np.max(np.abs(col[c]))), (c, d)
    for c in (c for c in header if c.startswith("tau")):
        d = np.max(np.abs(r.series[c] - col[c]))
        assert d <= 1e-13 * np.max(np.abs(col[c])), (c, d)
    rust_summary = json.loads((tmp_path / "summary.json").read_text())
    assert r.metrics["rms_e"] == pytest.approx(rust_summary["metrics"]["rms_e"], rel=1e-12)


class Failing:
    """Raises at t >= 0.05 s."""

    def start(self, q, qd):
        self.g = cosim.controller_model("scenarios/paper.json")

    def tick(self, s):
        if s.t >= 0.05:
            raise RuntimeError(f"the law gave up at t = {s.t:.3f} s")
        return self.g.gravity(s.q)


def test_an_exception_in_tick_aborts_with_its_traceback(tmp_path):
    r = cosim.run("scenarios/paper.json", controller=Failing(), out=tmp_path, figures=False)
    assert r.status == "aborted"
    reason = r.summary["abort"]["reason"]
    assert "RuntimeError: the law gave up at t = 0.050 s" in reason
    assert "Traceback (most recent call last)" in reason and "in tick" in reason
    assert r.summary["abort"]["time"] == pytest.approx(0.05)
    # The outputs are still written, marked aborted.
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["status"] == "aborted" and on_disk["abort"]["reason"] == reason
    assert r.series["t"][-1] < 0.05 + 1e-9
    assert r.summary["controller"]["kind"].startswith("python-failing-")


class WrongSize:
    def start(self, q, qd):
        pass

    def tick(self, s):
        return np.zeros(2)


def test_a_torque_of_the_wrong_size_aborts_naming_it():
    r = cosim.run("scenarios/paper.json", controller=WrongSize(), plant="analytic")
    assert r.status == "aborted"
    assert "expected 3 joint torques (N m) for the 3-joint arm" in r.summary["abort"]["reason"]


def test_sensed_carries_the_measured_state():
    seen = []

    class Probe:
        def start(self, q, qd):
            self.m = cosim.controller_model("scenarios/paper.json")

        def tick(self, s):
            seen.append((s.t, s.dt, s.q.copy(), s.qd.copy(), s.f.copy(), s.tau_e.copy()))
            return self.m.gravity(s.q)

    r = cosim.run("scenarios/paper.json", controller=Probe(), plant="analytic", overrides={"duration": 0.2})
    assert r.status == "completed"
    # One tick per logged row: every control period and the final state.
    assert len(seen) == len(r.series["t"])
    t, dt, q, qd, f, tau_e = seen[100]
    assert dt == 0.001 and t == r.series["t"][100]
    # paper.json has no sensor noise: the measured angles are the plant's.
    assert np.array_equal(q, [r.series[f"q{i}"][100] for i in (1, 2, 3)])
    assert f.shape == (2,) and tau_e.shape == (3,)


def test_sensed_arrays_a_law_keeps_are_never_overwritten():
    # The bridge refills s.q, s.qd, s.f, s.tau_e in place while the law holds no reference to
    # them (python/src/arrays.rs). Whatever a law keeps (the array, a view of it, s itself) or
    # alters (shape, dtype, the writeable flag) must still read as its own tick's values.
    kept, views, sensed, ids = [], [], [], []

    class Keeper:
        def start(self, q, qd):
            self.m = cosim.controller_model("scenarios/paper.json")
            self.k = 0

        def tick(self, s):
            ids.append(id(s.q))
            k, self.k = self.k, self.k + 1
            if k % 7 == 0:
                kept.append((k, s.q))  # the array itself
            elif k % 7 == 1:
                views.append((k, s.qd[1:]))  # a view holds its base
            elif k % 7 == 2:
                sensed.append((k, s))  # s holds all four
            elif k % 7 == 3:
                s.q.shape = (3, 1)  # altered, not kept
            elif k % 7 == 4:
                s.qd.flags.writeable = False
            elif k % 7 == 5:
                s.q.dtype = np.int64  # reinterprets the same 8-byte numbers
            return self.m.gravity(s.q.reshape(3).view(np.float64))

    r = cosim.run("scenarios/paper.json", controller=Keeper(), plant="analytic", overrides={"duration": 0.2})
    assert r.status == "completed"
    q = np.column_stack([r.series[f"q{i}"] for i in (1, 2, 3)])
    qd = np.column_stack([r.series[f"qd{i}"] for i in (1, 2, 3)])
    # paper.json has no sensor noise: the measured state is the plant's, bit for bit.
    for k, a in kept:
        assert np.array_equal(a, q[k]), k
    for k, v in views:
        assert np.array_equal(v, qd[k, 1:]), k
    for k, s in sensed:
        assert np.array_equal(s.q, q[k]) and np.array_equal(s.qd, qd[k]), k
    assert len(kept) + len(views) + len(sensed) > 80
    # Not kept, the array is reused (the point of the scheme: one object most ticks).
    assert len(set(ids)) < len(ids) // 2


def test_a_law_object_without_tick_is_refused():
    class Nothing:
        pass

    with pytest.raises(cosim.ControllerError, match="start\\(q, qd\\) and tick\\(s\\)"):
        cosim.run("scenarios/paper.json", controller=Nothing())


def test_controller_model_matches_the_closed_forms():
    m = cosim.controller_model("scenarios/paper.json")
    q = np.array([1.022148, 1.609267, -2.631415])
    qd = np.array([0.3, -0.2, 0.1])
    assert m.n == 3
    # x0 = [0.4, 2.0] at the paper's q0 (docs/reference/scenario.md, "initial"): to the 6 digits q0 is given in.
    assert np.allclose(m.tip(q), [0.4, 2.0], atol=1e-5)
    M = m.mass_matrix(q)
    assert np.array_equal(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)
    J = m.jacobian(q)
    ts = m.task_space(q, qd)
    # Λ = (J M⁻¹ Jᵀ)⁻¹ and J J# = I: identities that hold to round-off (|M| ~ 10, cond ~ 10).
    assert np.allclose(ts["lambda"], np.linalg.inv(J @ np.linalg.solve(M, J.T)), rtol=1e-12)
    assert np.allclose(J @ ts["j_sharp"], np.eye(2), atol=1e-12)
    assert np.allclose(m.bias(q, qd), m.coriolis(q, qd) @ qd + m.gravity(q), rtol=0, atol=1e-12)
    # J̇ q̇ against a central difference of J along q̇ (h = 1e-6: truncation ~1e-12, round-off
    # ~1e-10 of |J| ~ 2, so 1e-8 is what the difference itself can resolve).
    h = 1e-6
    jdot = (m.jacobian(q + h * qd) - m.jacobian(q - h * qd)) / (2 * h)
    assert np.allclose(m.jdot_qd(q, qd), jdot @ qd, atol=1e-8)
    d = m.dynamics(q, qd)
    assert np.array_equal(d["mass_matrix"], M) and np.array_equal(d["jacobian"], J)
    with pytest.raises(ValueError, match="q: expected 3 values"):
        m.tip([0.0, 0.0])
