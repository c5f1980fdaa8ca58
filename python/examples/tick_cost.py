"""The per-tick cost of a Python loop against the Rust one: the median and
99th percentile of the controller update (``ctrl_tick_p50_us``,
``ctrl_tick_p99_us``: outer loop + inner loop, wall clock) on press_and_hold,
with the built-in loops and with a Python outer or inner loop in their place.

    python python/examples/tick_cost.py
"""

import math
from pathlib import Path

import numpy as np

import implab

PRESS = Path(__file__).resolve().parents[2] / "scenarios" / "press_and_hold.toml"


class NormalAdmittance:
    """A first-order admittance on the task z (examples/normal_admittance.rs)."""

    def __init__(self, k_n_m=2000.0, b_n_s_m=4000.0):
        self.k, self.b = k_n_m, b_n_s_m

    def start(self, n_joints, period_s):
        self.a, self.e = math.exp(-self.k * period_s / self.b), 0.0

    def update(self, tick):
        z = [row[2] for row in tick.task_frame]
        f_z = sum(zi * fi for zi, fi in zip(z, tick.f_int[:3]))
        self.e = self.e * self.a + (1.0 - self.a) * (f_z + tick.f_des_n) / self.k
        p = [d - self.e * zi for d, zi in zip(tick.desired_position_m, z)]
        return p, tick.desired_quat_wxyz, tick.desired_twist, tick.desired_accel


class PassThrough:
    """The cheapest outer loop: x_r = x_d (the cost of the call itself)."""

    def update(self, tick):
        return tick.desired_position_m, tick.desired_quat_wxyz


class TaskPd:
    """τ = Jᵀ(Kp e + Kd (v_r − J q̇)) + g with numpy (python/tests' gains)."""

    kp = np.array([4.0e4] * 3 + [100.0] * 3)
    kd = np.array([600.0] * 3 + [5.0] * 3)

    def update(self, t):
        j = np.asarray(t.task_jacobian)
        f = self.kp * np.asarray(t.e) + self.kd * (np.asarray(t.v_r) - j @ np.asarray(t.qd_rad_s))
        return (j.T @ f + np.asarray(t.gravity_nm)).tolist()


def main():
    rows = [
        ("built-in (Rust) impedance outer + TDC inner", {}),
        ("Python outer: pass-through", {"outer": PassThrough()}),
        ("Python outer: normal admittance", {"outer": NormalAdmittance()}),
        ("Python inner: task-space PD (numpy)", {"inner": TaskPd()}),
    ]
    print("| loop | ctrl tick p50, µs | p99, µs | run wall, s |")
    print("|---|---|---|---|")
    for what, loops in rows:
        r = implab.run(PRESS, pandas=False, **loops)
        m = r.metrics
        print(f"| {what} | {m['ctrl_tick_p50_us']:.1f} | {m['ctrl_tick_p99_us']:.1f} | {r.wall_s:.2f} |")


if __name__ == "__main__":
    main()
