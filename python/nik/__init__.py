"""nik: inverse kinematics for robot arms, from Python.

Robots (presets, TOML robot files, URDF chains), forward kinematics and
Jacobians, and every IK solver of the ``nik`` command line over numpy
batches: ``Robot.ik`` takes ``(N, 3)`` positions (and ``(N, 4)``
quaternions ``qx, qy, qz, qw`` for full poses) and returns ``(N, dof)``
joints with a ``converged`` mask, each answer judged by FK. The work runs
in Rust on all cores with the GIL released.

    >>> import nik
    >>> arm = nik.Robot("sim")
    >>> p, o = arm.fk(arm.home)
    >>> r = arm.ik(p)
    >>> bool(r.converged)
    True

Models (``Model.load``, ``Model.predict``), datasets (``dataset``,
``Dataset``) and training (``train``) are those of ``nik dataset``,
``nik train`` and ``nik predict``.

numpy is imported on first use, not by ``import nik``.
"""

from ._nik import (
    Dataset,
    IkResult,
    Model,
    Robot,
    __version__,
    dataset,
    presets,
    solvers,
    train,
)

__all__ = [
    "Dataset",
    "IkResult",
    "Model",
    "Robot",
    "__version__",
    "dataset",
    "presets",
    "solvers",
    "train",
]

