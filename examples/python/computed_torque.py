"""A task-space computed-torque law written in NumPy against cosim's controller model: the
same law as examples/computed_torque/law.rs (the registry issue's example), term for term:

    tau = J^T [Lambda (xdd_imp + Kp (x_imp - x) + Kd (xd_imp - xd) - Jdot qd) - f]
          + C qd + g + b o qd + N^T (Kn (q* - q) - Dn qd)

with N^T = I - J^T J#^T the dynamically consistent projector and x_imp the target's ideal
response (12) driven by the measured force. `python/tests/test_laws.py` holds it to the Rust
law's trajectory.
"""

import numpy as np

import cosim


def gain(value, n):
    """A gain as the scenario writes it: a number (x I), a diagonal list or a list of rows."""
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        return float(a) * np.eye(n)
    if a.ndim == 1:
        return np.diag(a)
    return a


class ComputedTorque:
    """factory(model, params) for cosim.register: one fresh law per run."""

    PARAMS = [
        {"name": "kp", "unit": "1/s²", "default": 400.0, "meaning": "tracking stiffness Kp (× I)"},
        {"name": "kd", "unit": "1/s", "default": 40.0, "meaning": "tracking damping Kd (× I)"},
        {"name": "kq", "unit": "N m/rad", "default": 100.0, "kind": "gain", "meaning": "posture stiffness Kn, N × N"},
        {"name": "dn", "unit": "N m s/rad", "default": 300.0, "kind": "gain", "meaning": "posture damping Dn, N × N"},
    ]

    def __init__(self, model, params):
        n = model.n
        self.model = model
        self.kp = float(params.get("kp", 400.0))
        self.kd = float(params.get("kd", 40.0))
        self.kn = gain(params.get("kq", 100.0), n)
        self.dn = gain(params.get("dn", 300.0), n)
        posture = params.get("posture")
        self.posture = None if posture is None else np.asarray(posture, dtype=np.float64)
        self.ideal = cosim.IdealImpedance(params["target"], params["x0"])
        self.kf, self.kd_t, self.kp_t = self.ideal.kf, self.ideal.kd, self.ideal.kp
        self.x0 = self.ideal.x0
        self.eye = np.eye(n)
        self.e = np.zeros(2)

    def start(self, q, qd):
        # x_imp starts at the measured tip, at its velocity (the Rust law does the same).
        self.ideal.reset(self.model.tip(q), self.model.tip_velocity(q, qd))
        if self.posture is None:
            self.posture = q.copy()

    def channels(self):
        return [("ct_ex", "m"), ("ct_ey", "m")]

    def record(self):
        return self.e

    def tick(self, s):
        d = self.model.dynamics(s.q, s.qd)
        task = self.model.task_space(s.q, s.qd)
        x_imp, xd_imp = self.ideal.x, self.ideal.xd
        xdd_imp = self.kf @ s.f - self.kd_t @ xd_imp - self.kp_t @ (x_imp - self.x0)
        self.e = x_imp - d["x"]
        a = xdd_imp + self.kp * self.e + self.kd * (xd_imp - d["xd"]) - d["jdot_qd"]
        j = d["jacobian"]
        nt = self.eye - j.T @ task["j_sharp"].T
        tau = (
            j.T @ (task["lambda"] @ a - s.f)
            + d["bias"]
            + d["damping"] * s.qd
            + nt @ (self.kn @ (self.posture - s.q) - self.dn @ s.qd)
        )
        self.ideal.step(s.f, s.dt)
        return tau


def register(name="numpy-computed-torque"):
    """Registers the law under `name` (once per process) and returns the name."""
    if name not in {c["name"] for c in cosim.controllers()}:
        cosim.register(
            name,
            ComputedTorque,
            summary="task-space computed torque tracking x_imp, in NumPy (examples/python)",
            params=ComputedTorque.PARAMS,
        )
    return name
