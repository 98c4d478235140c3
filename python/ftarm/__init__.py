"""ftarm from Python: a toolkit for fault-tolerant robot manipulators.

Robots load from ftarm robot files, URDF or DH parameters (:class:`Robot`); the dynamics use
the names Pinocchio and the Robotics Toolbox users know (``rnea``, ``crba``/``inertia``,
``coriolis``, ``gravity``, ``aba``/``forward_dynamics``; see docs/python.md for the map), and
every one of them also takes stacked ``(T, n)`` arrays, looped in Rust with the GIL released.

Errors are exceptions, one class per crate (``KinematicsError``, ``DynamicsError``, ...) under
the common base :class:`FtarmError`, with the crate's one-line message; an array of the wrong
shape raises :class:`ShapeError` (a ``ValueError``) naming the argument and the shape expected.
"""

from ._ftarm import *  # noqa: F401,F403  (the native module; see __init__.pyi)
from ._ftarm import __all__ as _native_all
from ._ftarm import SIMD, __version__

__all__ = list(_native_all)
