"""Type stubs of implab's native module (built from python/src by maturin)."""

from typing import Any, Dict, List, Optional, Sequence, Tuple

__version__: str

class ImplabError(Exception):
    """A run that could not be built, carried out or written."""

class ScenarioError(ImplabError):
    """A bad scenario, and where."""

    #: The scenario file.
    file: str
    #: 1-based line of the offending key (None: not in the file, e.g. an override).
    line: Optional[int]
    #: The dotted key (None where the message names none).
    key: Optional[str]
    #: What is wrong.
    message: str

class InnerTick:
    """What a Python inner loop gets every control tick (base frame, SI)."""

    #: Joint positions from the encoders, rad.
    q_rad: List[float]
    #: Joint velocities from the encoders, rad/s.
    qd_rad_s: List[float]
    #: Tool-point position, forward kinematics of the encoders, m.
    position_m: List[float]
    #: Tool orientation, quaternion (w, x, y, z).
    quat_wxyz: List[float]
    #: Geometric Jacobian at the tool point: 6 rows (v; ω) of N.
    jacobian: List[List[float]]
    #: Task Jacobian: N rows (the task rows) of N.
    task_jacobian: List[List[float]]
    #: Task error x_r − x on the task rows, m and rad.
    e: List[float]
    #: Reference position x_r, m.
    x_r_m: List[float]
    #: Reference orientation, quaternion (w, x, y, z).
    x_r_quat_wxyz: List[float]
    #: Reference velocity on the task rows, m/s and rad/s.
    v_r: List[float]
    #: Reference acceleration on the task rows, m/s² and rad/s².
    a_r: List[float]
    #: Measured interaction wrench [force N; moment N·m] the robot exerts.
    f_int: List[float]
    #: Gravity torque of the URDF's model at q, N·m.
    gravity_nm: List[float]

class OuterTick:
    """What a Python outer loop gets every control tick (base frame, SI)."""

    #: Desired position x_d, m.
    desired_position_m: List[float]
    #: Desired orientation, quaternion (w, x, y, z).
    desired_quat_wxyz: List[float]
    #: Desired twist [v m/s; ω rad/s].
    desired_twist: List[float]
    #: Desired acceleration [a m/s²; α rad/s²].
    desired_accel: List[float]
    #: Task frame rotation, 3 rows of 3 (columns: task axes; z the contact normal).
    task_frame: List[List[float]]
    #: Measured tool position, m.
    position_m: List[float]
    #: Measured tool orientation, quaternion (w, x, y, z).
    quat_wxyz: List[float]
    #: Measured interaction wrench [force N; moment N·m] the robot exerts.
    f_int: List[float]
    #: Desired normal force, N (pressing positive; 0 where none is asked).
    f_des_n: float

def run(
    path: str,
    overrides: Optional[Dict[str, Any]] = ...,
    inner: Any = ...,
    outer: Any = ...,
) -> Dict[str, Any]: ...
def check(paths: Sequence[str]) -> List[Dict[str, Any]]: ...
def sweep(
    path: str,
    out: str,
    overrides: Optional[Dict[str, Any]] = ...,
    jobs: Optional[int] = ...,
) -> Dict[str, Any]: ...
def metric_names() -> List[str]: ...
