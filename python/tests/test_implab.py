"""implab from Python: runs, overrides, errors, sweeps, checks and Python
loops, held against the physics of press_and_hold (the steady force of two
springs in series) and against the Rust loop's own figures."""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

import implab

ROOT = Path(__file__).resolve().parents[2]
PRESS = ROOT / "scenarios" / "press_and_hold.toml"
# press_and_hold: K_d = 1000 N/m (impedance z), k_e = 1e5 N/m (table), 10 mm deep
K_D, K_E, DEPTH = 1000.0, 1.0e5, 0.01
# shorter phases: 0.5 s approach, 0.5 s descent, 1.5 s press, 0.5 s retract
SHORT = {
    "trajectory.approach_s": 0.5,
    "trajectory.descend_s": 0.5,
    "trajectory.press_s": 1.5,
    "trajectory.wipe_s": 0.1,
    "trajectory.hold_s": 0.1,
    "trajectory.retract_s": 0.5,
}


def series(k_a, k_b, depth):
    """Steady force of springs k_a and k_b in series pressed `depth`, N."""
    return k_a * k_b / (k_a + k_b) * depth


def held_force(r):
    """Mean true normal force over the last 0.5 s of the press, N."""
    tr = r.trace
    t = np.asarray(tr["t_s"])
    f = np.asarray(tr["contact_normal_n"])
    planned = np.asarray(tr["planned_contact"])
    end = t[planned].max()
    window = planned & (t > end - 0.5)
    return float(f[window].mean())


@pytest.fixture(scope="module")
def base():
    return implab.run(PRESS, SHORT, pandas=False)


def test_a_run_gives_every_figure_and_the_whole_trace(base):
    assert set(implab.metric_names()) <= set(base.metrics)
    assert base.diverged is None
    assert base.metrics["diverged"] == 0.0
    # NaN figures say why
    for name, value in base.metrics.items():
        if math.isnan(value):
            assert base.notes.get(name), name
    tr = base.trace
    assert isinstance(tr["t_s"], np.ndarray)
    assert len(tr["t_s"]) == base.ticks
    assert np.allclose(np.diff(tr["t_s"]), 1e-3)
    assert {"q1_rad", "tau6_nm", "ft_sensor_meas_fz_n", "p_r_z_m"} <= set(tr)
    assert tr["planned_contact"].dtype == bool
    # the oracle of the metrics contract: K_d k_e / (K_d + k_e) depth
    assert held_force(base) == pytest.approx(series(K_D, K_E, DEPTH), rel=0.03)


def test_an_override_changes_the_physics_as_it_should():
    k_e = 1.0e4
    r = implab.run(PRESS, {**SHORT, "table.stiffness_n_m": k_e}, pandas=False)
    assert held_force(r) == pytest.approx(series(K_D, k_e, DEPTH), rel=0.03)


def test_the_trace_is_a_dataframe_where_pandas_is_installed():
    pd = pytest.importorskip("pandas")
    r = implab.run(PRESS, SHORT)
    assert isinstance(r.trace, pd.DataFrame)
    assert len(r.trace) == r.ticks


def test_a_bad_value_names_its_file_line_and_key(tmp_path):
    text = PRESS.read_text().replace("stiffness_n_m = 1.0e5", "stiffness_n_m = -1.0")
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('"../assets', f'"{ROOT}/assets'))
    with pytest.raises(implab.ScenarioError) as info:
        implab.run(bad)
    e = info.value
    assert e.file == str(bad)
    assert e.key == "table.stiffness_n_m"
    line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if "-1.0" in l)
    assert e.line == line
    assert isinstance(e, implab.ImplabError)


def test_a_bad_override_names_its_key():
    with pytest.raises(implab.ScenarioError) as info:
        implab.run(PRESS, {"table.stiffness_n_m": "stiff"})
    assert info.value.key == "table.stiffness_n_m"
    assert info.value.line is None
    with pytest.raises(TypeError):
        implab.run(PRESS, {"table.stiffness_n_m": object()})


@pytest.mark.parametrize("pandas", [False, True])
def test_a_sweep_gives_its_summary(tmp_path, pandas):
    if pandas:
        pytest.importorskip("pandas")
    grid = {"seeds": 1, "grid": [{"key": "table.stiffness_n_m", "values": [1.0e4, 1.0e5]}]}
    s = implab.sweep(PRESS, tmp_path / "sw", {**SHORT, "sweep": grid}, jobs=2, pandas=pandas)
    assert s.status == {"ok": 2, "diverged": 0, "failed": 0}
    assert list(s.summary["table.stiffness_n_m"]) == [1.0e4, 1.0e5]
    assert list(s.summary["status"]) == ["ok", "ok"]
    # the seeds exactly (63 bits: not through a float), and the figures the
    # single runs' bit for bit (a sweep reproduces a run)
    seed = int(s.summary["seed"][1])
    assert str(seed) == Path(s.path).read_text().splitlines()[2].split(",")[1]
    one = implab.run(PRESS, {**SHORT, "table.stiffness_n_m": 1.0e5, "seed": seed}, pandas=False)
    assert s.summary["imp_track_rms_m"][1] == one.metrics["imp_track_rms_m"]


def test_runs_and_sweeps_record_the_build(base, tmp_path):
    # the git revision of the checkout built (never "unknown" from a clone)
    assert re.fullmatch(r"\d+\.\d+\.\d+\+[0-9a-f]{12}(\.dirty(\.[0-9a-f]{8})?)?", base.code_version)
    grid = {"seeds": 1, "grid": [{"key": "table.stiffness_n_m", "values": [1.0e5]}]}
    implab.sweep(PRESS, tmp_path / "sw", {**SHORT, "sweep": grid}, jobs=1, pandas=False)
    manifest = json.loads((tmp_path / "sw" / "manifest.json").read_text())
    assert manifest["code_version"] == base.code_version


def test_check_holds_the_bounds():
    (result,) = implab.check(PRESS)
    assert result["bounds"] == 3
    assert result["failed"] == []


class NormalAdmittance:
    """The massless admittance of examples/normal_admittance.rs in Python:
    B ė + K e = F_z + F_des on the task z, x_r = x_d − e ẑ."""

    def __init__(self, k_n_m, b_n_s_m):
        self.k, self.b, self.e = k_n_m, b_n_s_m, 0.0
        self.ticks = 0

    def start(self, n_joints, period_s):
        self.a = math.exp(-self.k * period_s / self.b)
        self.e = 0.0

    def update(self, tick):
        self.ticks += 1
        z = [row[2] for row in tick.task_frame]
        f_z = sum(zi * fi for zi, fi in zip(z, tick.f_int[:3]))
        self.e = self.e * self.a + (1.0 - self.a) * (f_z + tick.f_des_n) / self.k
        p = [d - self.e * zi for d, zi in zip(tick.desired_position_m, z)]
        return p, tick.desired_quat_wxyz, tick.desired_twist, tick.desired_accel


def test_a_python_outer_loop_holds_the_force_of_its_own_stiffness():
    k = 2000.0
    outer = NormalAdmittance(k, 4000.0)
    r = implab.run(PRESS, SHORT, outer=outer, pandas=False)
    assert r.diverged is None
    assert outer.ticks == r.ticks
    # the admittance's K in series with the table: not the scenario's K_d
    assert held_force(r) == pytest.approx(series(k, K_E, DEPTH), rel=0.03)


class TaskPd:
    """A task-space PD with gravity compensation: τ = Jᵀ(Kp e + Kd (v_r − J q̇)) + g,
    stiff on the position rows (N/m, N·s/m), soft on the rotation rows
    (N·m/rad, N·m·s/rad) where the wrist's small inertia needs it."""

    def __init__(self, kp=(4.0e4,) * 3 + (100.0,) * 3, kd=(600.0,) * 3 + (5.0,) * 3):
        self.kp, self.kd = np.asarray(kp), np.asarray(kd)

    def update(self, t):
        j = np.asarray(t.task_jacobian)
        v = j @ np.asarray(t.qd_rad_s)
        f = self.kp * np.asarray(t.e) + self.kd * (np.asarray(t.v_r) - v)
        return list(j.T @ f + np.asarray(t.gravity_nm))


def test_a_python_inner_loop_drives_the_arm():
    r = implab.run(PRESS, SHORT, inner=TaskPd(), pandas=False)
    assert r.diverged is None
    # pressed, the PD's position stiffness is a third spring in series with the
    # impedance's K_d and the table's k_e
    kp = TaskPd().kp[2]
    assert held_force(r) == pytest.approx(1.0 / (1.0 / K_D + 1.0 / kp + 1.0 / K_E) * DEPTH, rel=0.01)
    # in free motion a PD without the arm's inertia lags by about M·a/Kp (2.5 mm
    # at 4e4 N/m on the M1013's fast short approach): four times the stiffness
    # (twice the damping) tracks at least 2.5 times closer
    stiff = TaskPd(kp=(1.6e5,) * 3 + (400.0,) * 3, kd=(1200.0,) * 3 + (10.0,) * 3)
    r4 = implab.run(PRESS, SHORT, inner=stiff, pandas=False)
    assert r4.diverged is None
    assert r4.metrics["free_track_rms_m"] < r.metrics["free_track_rms_m"] / 2.5


def test_an_exception_in_a_python_loop_is_raised():
    class Broken:
        def update(self, tick):
            raise RuntimeError("broken loop")

    with pytest.raises(RuntimeError, match="broken loop"):
        implab.run(PRESS, SHORT, inner=Broken())

    class Short:
        def update(self, tick):
            return [0.0]

    with pytest.raises(ValueError, match="6 joints"):
        implab.run(PRESS, SHORT, inner=Short())
