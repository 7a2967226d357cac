"""Type stubs of nik's extension module (crates/nik-py). The docstrings
at run time (`help(nik.Robot.ik)`) are the full documentation."""

from os import PathLike
from typing import Any, Callable, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
StrPath = Union[str, PathLike]

def presets() -> list[str]:
    """The robot names `Robot(name)` knows without a file."""

def solvers() -> list[str]:
    """The solver names of `Robot.ik(solver=...)`, in the registry's order."""

class Robot:
    """An arm: a preset, a TOML robot file or the chain of a URDF file."""

    def __init__(self, name: StrPath, base: Optional[str] = None, tip: Optional[str] = None) -> None: ...
    @staticmethod
    def from_urdf(path: StrPath, base: Optional[str] = None, tip: Optional[str] = None) -> "Robot": ...
    @staticmethod
    def from_toml(path: StrPath) -> "Robot": ...
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def joint_kinds(self) -> list[str]:
        """``"revolute"``, ``"continuous"`` or ``"prismatic"`` per joint."""
    @property
    def limits(self) -> FloatArray:
        """``(dof, 2)``: lower, upper per joint (rad; m for prismatic)."""
    @property
    def home(self) -> FloatArray:
        """``(dof,)``: where solvers start without current joints."""
    def to_urdf(self) -> str: ...
    def to_toml(self) -> Optional[str]: ...
    def fk(self, q: ArrayLike, threads: Optional[int] = None) -> Tuple[FloatArray, FloatArray]:
        """Positions ``(N, 3)`` m and quaternions ``(N, 4)`` (qx, qy, qz, qw; qw >= 0) of joints
        ``(N, dof)``; ``(3,)`` and ``(4,)`` for joints ``(dof,)``."""
    def jacobian(self, q: ArrayLike) -> FloatArray:
        """``(6, dof)`` for ``(dof,)`` joints, ``(N, 6, dof)`` for ``(N, dof)``: linear rows, then angular."""
    def ik(
        self,
        positions: ArrayLike,
        orientations: Optional[ArrayLike] = None,
        current: Optional[ArrayLike] = None,
        *,
        solver: Optional[str] = None,
        model: Union["Model", StrPath, None] = None,
        tolerance: Optional[float] = None,
        orientation_tolerance: Optional[float] = None,
        refine: Optional[int] = None,
        max_iterations: Optional[int] = None,
        net_passes: Optional[int] = None,
        threads: Optional[int] = None,
        allow_other_robot: bool = False,
    ) -> "IkResult":
        """Every target solved once (as ``nik ik --targets``), judged by FK."""

class IkResult:
    """The answers of `Robot.ik`: arrays over the N targets (the batch axis dropped for one target)."""

    @property
    def joints(self) -> FloatArray: ...
    @property
    def residual_m(self) -> Any: ...
    @property
    def residual_rad(self) -> Any:
        """``None`` for position targets."""
    @property
    def converged(self) -> Any: ...
    @property
    def solver_stage(self) -> Any:
        """A list of stage names (``None`` for one-stage solvers)."""
    @property
    def us(self) -> Any:
        """Each solve's wall time, µs."""
    @property
    def errors(self) -> Any:
        """Why the solver gave no joints, per target (``None`` where it did)."""
    @property
    def solver(self) -> str: ...
    @property
    def settings(self) -> str: ...
    @property
    def tolerance_m(self) -> float: ...
    @property
    def tolerance_rad(self) -> float: ...
    @property
    def seconds(self) -> float: ...
    @property
    def success_rate(self) -> float: ...
    def __len__(self) -> int: ...

class Model:
    """A trained model (a ``.nikm`` file)."""

    @staticmethod
    def load(path: StrPath) -> "Model": ...
    def save(self, path: StrPath) -> None: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def target(self) -> str:
        """``"position"`` or ``"pose"``."""
    @property
    def has_cold_start(self) -> bool: ...
    @property
    def metadata(self) -> dict[str, Any]: ...
    def predict(
        self, rows: ArrayLike, threads: Optional[int] = None
    ) -> Tuple[FloatArray, FloatArray, Optional[FloatArray]]:
        """``nik predict``: joints ``(N, dof)``, position errors ``(N,)``, orientation errors or ``None``."""

class Dataset:
    """Rows ``x, y, z[, qx, qy, qz, qw], q1_in..qn_in, q1..qn`` (SPEC 2)."""

    @staticmethod
    def load(path: StrPath) -> "Dataset": ...
    def save(self, path: StrPath) -> None: ...
    @property
    def columns(self) -> list[str]: ...
    @property
    def dof(self) -> int: ...
    @property
    def is_pose(self) -> bool: ...
    @property
    def array(self) -> FloatArray: ...
    def __len__(self) -> int: ...

def dataset(
    robot: Robot,
    *,
    grid: Optional[int] = None,
    random: Optional[int] = None,
    samples: int = 5,
    eps: float = 0.2,
    seed: int = 0,
    pose: bool = False,
) -> Dataset: ...
def train(
    robot: Robot,
    data: Dataset,
    *,
    optimizer: str = "adam",
    activation: str = "swish",
    loss: str = "mse",
    seed: int = 0,
    protocol: str = "nik",
    epochs: Optional[int] = None,
    batch: Optional[int] = None,
    lr: Optional[float] = None,
    hidden: Optional[Sequence[int]] = None,
    patience: Optional[int] = None,
    early_stopping: Optional[bool] = None,
    threads: Optional[int] = None,
    cold_start: bool = False,
    cold_start_rows: int = 65536,
    progress: Optional[Callable[[dict[str, Any]], Any]] = None,
) -> Model: ...
