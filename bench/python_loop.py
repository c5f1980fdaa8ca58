#!/usr/bin/env python3
"""The control loop a Python user writes with MuJoCo from PyPI and numpy.

The default scenario (scenarios/press_and_wipe.toml) as a plain script: the
Doosan M1013 of assets/doosan_m1013/scene_table.xml under position-based
impedance control, the target impedance of eq. (1) on the table normal
(exact zero-order-hold discretisation) around a time-delay controller (TDC,
eq. 6) on all six Cartesian rows, at 1 kHz with two 0.5 ms physics steps per
tick, MuJoCo's own sleeping switched on (the dinnerware may sleep; the
actuated arm never does).

Per control tick:
  - encoders: the arm's joint positions and velocities;
  - F/T sensor: MuJoCo's force and torque sensors at the `ft_sensor` site,
    the tool's weight removed with the model's tool mass and centre of mass,
    moved to the tool point: F_int, the wrench the robot exerts (base frame);
  - the tool point's pose from MuJoCo's kinematics and its 6x6 Jacobian
    (mj_jacSite);
  - the desired trajectory (piecewise minimum-jerk: approach, descend, press,
    wipe, hold, retract);
  - impedance (z of the table frame): e_{k+1} = Phi e_k + Gamma F_int,z;
    x_r = x_d - e;
  - TDC: u = a_r + K1 (v_r - v) + K2 (x_r - x),
    H = F(t-L) - Mx(t-L) (v - v(t-L))/L - F_int(t-L),
    F = Mx u + H + F_int, Mx = J^-T Mbar J^-1, tau = J^T F.
Per physics step (two per tick): the table's compliant surface, a
spring-damper with regularised Coulomb friction integrated over the pad's
face at 8 x 8 Gauss points (numpy, vectorised), applied to the tool body as
xfrc_applied; then mj_step1/mj_step2.

The law, gains and impedance are those of scenarios/press_and_wipe.toml;
the sensor is ideal (no noise model) and the controller's kinematics are
MuJoCo's (no separate URDF model).

Output: one line of JSON on stdout (see bench/README.md), e.g.
  {"loop": "python", ..., "ticks_per_s": <control ticks per wall-clock second>, ...}
"""

import argparse
import json
import math
import os
import platform
import sys
import time

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_SCENE = os.path.join(HERE, "..", "assets", "doosan_m1013", "scene_table.xml")

# scenarios/press_and_wipe.toml
PERIOD_S = 0.001
TIMESTEP_S = 0.0005
TABLE_POS_M = np.array([0.75, 0.0, 0.10])
TABLE_HALF_M = (0.5, 0.4)  # the table top's half extents (scene_table.xml)
SURFACE_K_N_M = 1.0e5
SURFACE_B_N_S_M = 200.0
SURFACE_MU = 0.3
SLIP_SPEED_M_S = 1e-3
APPROACH_HEIGHT_M = 0.05
PRESS_DEPTH_M = 0.01
WIPE_START_M = (-0.20, -0.05)
WIPE_END_M = (0.20, -0.05)
DURATIONS_S = (2.0, 2.0, 1.0, 3.0, 1.0, 1.0)  # approach descend press wipe hold retract
IMP_M_KG, IMP_B_N_S_M, IMP_K_N_M = 2.0, 600.0, 1000.0  # z of the table frame
M_BAR = np.array([1.0, 1.0, 0.5, 0.1, 0.1, 0.1])
K1 = np.full(6, 40.0)
K2 = np.full(6, 400.0)
COND_MAX = 1e3
DLS_LAMBDA = 1e-2

JOINTS = [f"joint_{i}" for i in range(1, 7)]
ACTUATORS = [f"act_{i}" for i in range(1, 7)]


def expm(a):
    """Matrix exponential by scaling and squaring of a Taylor series."""
    s = max(0, int(math.ceil(math.log2(max(np.abs(a).sum(axis=1).max(), 1e-300)))) + 1)
    b = a / 2.0**s
    out, term = np.eye(len(a)), np.eye(len(a))
    for n in range(1, 30):
        term = term @ b / n
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def zoh(m, b, k, h):
    """Exact zero-order-hold discretisation of m e'' + b e' + k e = f: (Phi, Gamma)."""
    aug = np.zeros((3, 3))
    aug[:2, :2] = [[0.0, 1.0], [-k / m, -b / m]]
    aug[1, 2] = 1.0 / m
    e = expm(aug * h)
    return e[:2, :2], e[:2, 2]


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def log_so3(r):
    """Rotation vector of a rotation matrix."""
    c = max(-1.0, min(1.0, 0.5 * (np.trace(r) - 1.0)))
    angle = math.acos(c)
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-9:
        return 0.5 * w
    if math.pi - angle < 1e-6:
        # near pi the skew part vanishes: (R + I)/2 = k k^T
        s = 0.5 * (r + np.eye(3))
        i = int(np.argmax(np.diag(s)))
        return s[:, i] / math.sqrt(s[i, i]) * angle
    return w * (angle / (2.0 * math.sin(angle)))


def cross(a, b):
    """Cross product of two 3-vectors (np.cross costs ten times more on 3-vectors)."""
    return np.array(
        (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    )


def exp_so3(v):
    angle = np.linalg.norm(v)
    if angle < 1e-12:
        return np.eye(3)
    k = v / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * kx @ kx


class Plan:
    """Piecewise minimum-jerk press-and-wipe from the start pose."""

    def __init__(self, p0, r0):
        down = rot_x(math.pi)

        def at(xy, h):
            return TABLE_POS_M + np.array([xy[0], xy[1], h]), down

        poses = [
            (p0, r0),
            at(WIPE_START_M, APPROACH_HEIGHT_M),
            at(WIPE_START_M, -PRESS_DEPTH_M),
            at(WIPE_START_M, -PRESS_DEPTH_M),
            at(WIPE_END_M, -PRESS_DEPTH_M),
            at(WIPE_END_M, -PRESS_DEPTH_M),
            at(WIPE_END_M, APPROACH_HEIGHT_M),
        ]
        self.segments = []
        t0 = 0.0
        for i, dur in enumerate(DURATIONS_S):
            (pa, ra), (pb, rb) = poses[i], poses[i + 1]
            self.segments.append((t0, dur, pa, pb - pa, ra, log_so3(rb @ ra.T), 2 <= i <= 4))
            t0 += dur
        self.duration_s = t0

    def at(self, t):
        seg = self.segments[-1]
        for s in self.segments:
            if t < s[0] + s[1]:
                seg = s
                break
        t0, dur, pa, dp, ra, axis, contact = seg
        tau = min(1.0, max(0.0, (t - t0) / dur))
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
        ds = 30.0 * tau * tau * (1.0 - tau) ** 2 / dur
        dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * tau * tau) / (dur * dur)
        return (pa + dp * s, dp * ds, dp * dds, exp_so3(axis * s) @ ra, axis * ds, axis * dds, contact)


def patch_offsets(cells=4):
    """Composite two-point Gauss-Legendre offsets on [-1, 1], 2 per cell."""
    g = 0.5 / math.sqrt(3.0)
    h = 1.0 / cells
    out = []
    for i in range(cells):
        mid = -1.0 + (2 * i + 1) * h
        out += [mid - 2.0 * g * h, mid + 2.0 * g * h]
    return np.array(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=DEFAULT_SCENE, help="MJCF scene (default: %(default)s)")
    ap.add_argument(
        "--duration-s",
        type=float,
        default=sum(DURATIONS_S),
        help="simulated time of the loop, s (default: the whole task, %(default)s)",
    )
    ap.add_argument("--no-sleep", action="store_true", help="leave MuJoCo's sleeping off")
    args = ap.parse_args()

    m = mujoco.MjModel.from_xml_path(args.scene)
    sleep = False
    if not args.no_sleep and hasattr(mujoco.mjtEnableBit, "mjENBL_SLEEP"):
        m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        sleep = True
    m.opt.timestep = TIMESTEP_S
    substeps = int(round(PERIOD_S / TIMESTEP_S))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)

    qadr = np.array([m.joint(j).qposadr[0] for j in JOINTS])
    dadr = np.array([m.joint(j).dofadr[0] for j in JOINTS])
    act = np.array([m.actuator(a).id for a in ACTUATORS])
    lo, hi = m.actuator_ctrlrange[act, 0], m.actuator_ctrlrange[act, 1]
    tcp = m.site("tcp").id
    ft = m.site("ft_sensor").id
    fadr = m.sensor_adr[m.sensor("ft_force").id]
    tadr = m.sensor_adr[m.sensor("ft_torque").id]
    tool = m.body("wiper").id
    pad = m.geom("tool_pad").id
    pad_half = m.geom_size[pad]
    tool_mass, tool_com = m.body_mass[tool], m.body_ipos[tool].copy()
    gravity = m.opt.gravity.copy()

    # hold still at the start: the actuators carry the bias torque
    tau0 = d.qfrc_bias[dadr].copy()
    d.ctrl[act] = np.clip(tau0, lo, hi)
    mujoco.mj_forward(m, d)

    plan = Plan(d.site_xpos[tcp].copy(), d.site_xmat[tcp].reshape(3, 3).copy())
    phi, gamma = zoh(IMP_M_KG, IMP_B_N_S_M, IMP_K_N_M, PERIOD_S)
    imp = np.zeros(2)  # deviation e, e' on the table normal

    offs = patch_offsets()
    # the 64 points on the pad's face: offsets along its x and y axes, m
    off_x = np.repeat(offs, len(offs))[:, None] * pad_half[0]
    off_y = np.tile(offs, len(offs))[:, None] * pad_half[1]
    share = 1.0 / len(off_x)
    skew = np.zeros((3, 3))
    vel6 = np.zeros(6)
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    diag_mbar = np.diag(M_BAR)

    def surface():
        """The table's pressure over the pad face on the tool body (xfrc_applied)."""
        r = d.geom_xmat[pad].reshape(3, 3)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, pad, vel6, 0)
        w = vel6[:3]
        # the 64 points' lever arms from the pad's centre, world frame, their
        # positions and velocities (v = v_c + w x arm = v_c - arm @ [w]x)
        lever = off_x * r[:, 0] + off_y * r[:, 1] + r[:, 2] * pad_half[2]
        pts = d.geom_xpos[pad] + lever
        skew[0, 1], skew[0, 2], skew[1, 2] = -w[2], w[1], -w[0]
        skew[1, 0], skew[2, 0], skew[2, 1] = w[2], -w[1], w[0]
        vel = vel6[3:] - lever @ skew
        local = pts - TABLE_POS_M
        inside = (np.abs(local[:, 0]) <= TABLE_HALF_M[0]) & (np.abs(local[:, 1]) <= TABLE_HALF_M[1])
        normal = share * (-SURFACE_K_N_M * local[:, 2] - SURFACE_B_N_S_M * vel[:, 2])
        normal = np.where(inside & (local[:, 2] < 0.0) & (normal > 0.0), normal, 0.0)
        # friction on the tangential velocity, then the normal force along z
        f = vel * (-SURFACE_MU * normal / np.sqrt(vel[:, 0] ** 2 + vel[:, 1] ** 2 + SLIP_SPEED_M_S**2))[:, None]
        f[:, 2] = normal
        # sum of the point forces and of their moments about the tool's centre of mass
        a = pts - d.xipos[tool]
        s = a.T @ f
        xfrc = d.xfrc_applied[tool]
        xfrc[:3] = f.sum(axis=0)
        xfrc[3], xfrc[4], xfrc[5] = s[1, 2] - s[2, 1], s[2, 0] - s[0, 2], s[0, 1] - s[1, 0]
        return xfrc[2]

    hist = None
    n_ticks = int(round(args.duration_s / PERIOD_S))
    held = []  # normal force on the pad during the hold, N
    t_hold = sum(DURATIONS_S[:4]) + 0.5
    start = time.perf_counter()
    for _ in range(n_ticks):
        mujoco.mj_step1(m, d)
        normal_n = surface()
        t = d.time

        # ---- controller: encoders, sensor, its own history
        q_dot = d.qvel[dadr]
        r_s = d.site_xmat[ft].reshape(3, 3)
        load_f = r_s.T @ (tool_mass * gravity)
        reading_f = -d.sensordata[fadr : fadr + 3] - load_f
        reading_t = -d.sensordata[tadr : tadr + 3] - cross(tool_com, load_f)
        f_on_tool = r_s @ reading_f
        x = d.site_xpos[tcp]
        r = d.site_xmat[tcp].reshape(3, 3)
        m_on_tool = r_s @ reading_t + cross(d.site_xpos[ft] - x, f_on_tool)
        f_int = -np.concatenate((f_on_tool, m_on_tool))

        p_d, v_d, a_d, r_d, w_d, al_d, contact = plan.at(t)
        out = phi @ imp + gamma * f_int[2]
        e_dd = (f_int[2] - IMP_B_N_S_M * out[1] - IMP_K_N_M * out[0]) / IMP_M_KG
        imp = out
        p_r, v_r, a_r = p_d.copy(), v_d.copy(), a_d.copy()
        p_r[2] -= imp[0]
        v_r[2] -= imp[1]
        a_r[2] -= e_dd

        mujoco.mj_jacSite(m, d, jacp, jacr, tcp)
        j = np.vstack((jacp[:, dadr], jacr[:, dadr]))
        j_inv = np.linalg.inv(j)
        cond = np.linalg.norm(j) * np.linalg.norm(j_inv)
        if cond > COND_MAX:
            lam = DLS_LAMBDA * (1.0 - COND_MAX / cond)
            j_inv = j.T @ np.linalg.inv(j @ j.T + lam * lam * np.eye(6))
        mx = j_inv.T @ diag_mbar @ j_inv
        xd = j @ q_dot
        e = np.concatenate((p_r - x, log_so3(r_d @ r.T)))
        e_dot = np.concatenate((v_r, w_d)) - xd
        u = np.concatenate((a_r, al_d)) + K1 * e_dot + K2 * e
        if hist is None:
            tde = j_inv.T @ tau0 - f_int
        else:
            f_prev, xd_prev, mx_prev, fint_prev = hist
            tde = f_prev - mx_prev @ ((xd - xd_prev) / PERIOD_S) - fint_prev
        f_cmd = mx @ u + tde + f_int
        hist = (f_cmd, xd, mx, f_int)
        tau = j.T @ f_cmd

        # ---- plant: two physics steps under this torque
        d.ctrl[act] = np.clip(tau, lo, hi)
        mujoco.mj_step2(m, d)
        for _ in range(substeps - 1):
            mujoco.mj_step1(m, d)
            surface()
            mujoco.mj_step2(m, d)
        if t >= t_hold and contact:
            held.append(normal_n)
    wall_s = time.perf_counter() - start

    if not np.all(np.isfinite(d.qpos)):
        sys.exit("the simulation diverged")
    result = {
        "loop": "python",
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "scene": os.path.relpath(args.scene, os.path.join(HERE, "..")),
        "sleep": sleep,
        "period_s": PERIOD_S,
        "substeps": substeps,
        "ticks": n_ticks,
        "wall_s": round(wall_s, 6),
        "ticks_per_s": round(n_ticks / wall_s, 1),
        "physics_steps_per_s": round(n_ticks * substeps / wall_s, 1),
        "awake_trees_end": int(d.ntree_awake) if hasattr(d, "ntree_awake") else None,
        "hold_normal_force_n": round(float(np.mean(held)), 3) if held else None,
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
