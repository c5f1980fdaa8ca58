"""implab from Python: run, sweep and check scenarios of the robot force and
impedance control testbed, read their metrics and traces as numpy arrays (or
pandas DataFrames where pandas is installed), and put a Python inner or outer
loop in place of the scenario's.

    >>> import implab
    >>> r = implab.run("scenarios/press_and_hold.toml",
    ...                overrides={"table.stiffness_n_m": 2.0e4})
    >>> r.metrics["imp_resid_rel"]
    >>> r.trace["contact_normal_n"]          # one value per control tick, N

Every column name carries its SI unit (``_m``, ``_m_s``, ``_n``, ``_nm``,
``_rad``, ``_s``); vectors are in the robot's base frame unless the name says
``sensor``. A bad scenario raises :class:`ScenarioError` with ``file``,
``line`` and ``key``.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import ImplabError, InnerTick, OuterTick, ScenarioError

__all__ = [
    "ImplabError",
    "InnerTick",
    "OuterTick",
    "RunResult",
    "ScenarioError",
    "SweepResult",
    "check",
    "metric_names",
    "run",
    "sweep",
]

__version__ = _native.__version__

PathLike = Union[str, "os.PathLike[str]"]


def _frame(columns: Dict[str, np.ndarray], as_pandas: Optional[bool]):
    """The columns as a pandas DataFrame where pandas is there (or asked
    for), else as the dict of numpy arrays itself."""
    if as_pandas is False:
        return columns
    try:
        import pandas as pd  # noqa: PLC0415 (optional dependency)
    except ImportError:
        if as_pandas:
            raise
        return columns
    return pd.DataFrame(columns)


@dataclass
class RunResult:
    """One run: its figures and its trace."""

    #: The figures of the metrics contract by name (NaN where one cannot be
    #: computed; ``notes`` says why).
    metrics: Dict[str, float]
    #: Why a figure is NaN, by name.
    notes: Dict[str, str]
    #: The trace: every column of ``trace.csv`` (one value per control tick,
    #: full precision), a pandas DataFrame or a dict of numpy arrays.
    trace: Any
    #: The frequency response (the columns of ``frf.csv``) for a run with
    #: ``[excitation]``, else None.
    frf: Any
    #: Control ticks run.
    ticks: int
    #: Simulation time of the last tick, s.
    end_s: float
    #: Wall time of the loop, s.
    wall_s: float
    #: None, or (time s, reason) where the run diverged.
    diverged: Optional[tuple] = None
    #: The code that ran it (``0.1.0+<git revision>[.dirty.<digest>]``), as
    #: the command line's outputs record it.
    code_version: str = ""


@dataclass
class SweepResult:
    """A finished sweep: its summary table and where it was written."""

    #: The summary (one row per run): a pandas DataFrame, or a dict of numpy
    #: arrays (numeric columns as floats, the others as str arrays).
    summary: Any
    #: The path of ``summary.csv``.
    path: str
    #: Runs by outcome: ``ok``, ``diverged``, ``failed``.
    status: Dict[str, int] = field(default_factory=dict)


def _columns(names: Sequence[str], data: Sequence[bytes]) -> Dict[str, np.ndarray]:
    out = {}
    for name, raw in zip(names, data):
        col = np.frombuffer(raw, dtype="<f8")
        out[name] = col.astype(bool) if name == "planned_contact" else col
    return out


def run(
    path: PathLike,
    overrides: Optional[Mapping[str, Any]] = None,
    *,
    inner: Any = None,
    outer: Any = None,
    pandas: Optional[bool] = None,
) -> RunResult:
    """Runs the scenario at ``path``.

    ``overrides`` sets dotted scenario keys (``{"table.stiffness_n_m":
    2e4, "controller.inner": "tdc_pid"}``), checked as the file is.
    ``inner`` / ``outer``: an object with ``update(tick)`` (and optionally
    ``start(n_joints, period_s)``) in place of the scenario's inner loop
    (it gets an :class:`InnerTick`, returns N joint torques, N·m) or outer
    loop (it gets an :class:`OuterTick`, returns the reference
    ``(position, quat_wxyz)`` or ``(position, quat_wxyz, twist, accel)``).
    ``pandas``: the trace as a DataFrame (default: where pandas is
    installed), or ``False`` for a dict of numpy arrays.
    """
    r = _native.run(os.fspath(path), dict(overrides or {}), inner, outer)
    trace = _columns(r["columns"], r["data"])
    frf = None
    if r.get("frf") is not None:
        f = r["frf"]
        frf = _frame({k: np.asarray(v, dtype=float) for k, v in f.items()}, pandas)
    return RunResult(
        metrics=dict(r["metrics"]),
        notes=dict(r["notes"]),
        trace=_frame(trace, pandas),
        frf=frf,
        ticks=r["ticks"],
        end_s=r["end_s"],
        wall_s=r["wall_s"],
        diverged=r["diverged"],
        code_version=r["code_version"],
    )


def _read_summary(path: str, pandas: Optional[bool]):
    if pandas is not False:
        try:
            import pandas as pd  # noqa: PLC0415

            # every float exactly as written: pandas 3 parses so by default
            # and deprecates the option that earlier versions need
            exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
            return pd.read_csv(path, **exact)
        except ImportError:
            if pandas:
                raise
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    out: Dict[str, np.ndarray] = {}
    for k, name in enumerate(header):
        cells = [r[k] for r in body]
        try:
            # whole numbers (the 63-bit seeds) exactly, as pandas reads them:
            # a float64 would round a seed to another run's
            out[name] = np.array([int(c) for c in cells], dtype=np.int64)
            continue
        except ValueError:
            pass
        try:
            out[name] = np.array([float(c) if c else np.nan for c in cells])
        except ValueError:
            out[name] = np.array(cells, dtype=str)
    return out


def sweep(
    path: PathLike,
    out: PathLike,
    overrides: Optional[Mapping[str, Any]] = None,
    *,
    jobs: Optional[int] = None,
    pandas: Optional[bool] = None,
) -> SweepResult:
    """Runs the ``[sweep]`` of the scenario at ``path`` (with
    ``overrides``, which may set ``sweep`` itself) on ``jobs`` threads
    (default: every core) into the folder ``out``, and reads its summary."""
    r = _native.sweep(os.fspath(path), os.fspath(out), dict(overrides or {}), jobs)
    return SweepResult(
        summary=_read_summary(r["summary"], pandas),
        path=r["summary"],
        status=dict(r["status"]),
    )


def check(paths: Union[PathLike, Sequence[PathLike]]) -> List[Dict[str, Any]]:
    """Runs every scenario (and case) with ``[expect]`` under ``paths``
    (files or folders) and holds it against its bounds: one dict per run
    with ``file``, ``case``, ``bounds`` and ``failed`` (a line per missed
    bound; empty: every bound holds)."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    return list(_native.check([os.fspath(p) for p in paths]))


def metric_names() -> List[str]:
    """The figures of the metrics contract, in their order."""
    return list(_native.metric_names())
