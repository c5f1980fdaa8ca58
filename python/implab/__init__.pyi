"""Type stubs of the implab package."""

import os
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Protocol, Sequence, Tuple, Union

from ._native import ImplabError as ImplabError
from ._native import InnerTick as InnerTick
from ._native import OuterTick as OuterTick
from ._native import ScenarioError as ScenarioError

__version__: str

PathLike = Union[str, "os.PathLike[str]"]

class InnerLoop(Protocol):
    """A Python inner loop: N joint torques (N·m) from an InnerTick."""

    def update(self, tick: InnerTick) -> Sequence[float]: ...

class OuterLoop(Protocol):
    """A Python outer loop: the reference x_r from an OuterTick, as
    (position, quat_wxyz) or (position, quat_wxyz, twist, accel)."""

    def update(self, tick: OuterTick) -> Sequence[Sequence[float]]: ...

@dataclass
class RunResult:
    metrics: Dict[str, float]
    notes: Dict[str, str]
    trace: Any
    frf: Any
    ticks: int
    end_s: float
    wall_s: float
    diverged: Optional[Tuple[float, str]] = ...
    code_version: str = ...

@dataclass
class SweepResult:
    summary: Any
    path: str
    status: Dict[str, int] = ...

def run(
    path: PathLike,
    overrides: Optional[Mapping[str, Any]] = ...,
    *,
    inner: Optional[InnerLoop] = ...,
    outer: Optional[OuterLoop] = ...,
    pandas: Optional[bool] = ...,
) -> RunResult: ...
def sweep(
    path: PathLike,
    out: PathLike,
    overrides: Optional[Mapping[str, Any]] = ...,
    *,
    jobs: Optional[int] = ...,
    pandas: Optional[bool] = ...,
) -> SweepResult: ...
def check(paths: Union[PathLike, Sequence[PathLike]]) -> List[Dict[str, Any]]: ...
def metric_names() -> List[str]: ...
