"""Pieces the planar APM laws (:mod:`~space_docking.control.apm`) and the SE(3) ones
(:mod:`~space_docking.control.apm_se3`) share: Table 3's speed schedule, the saturated
potential, the lazily computed internals, joint and null-space damping. Both law modules
import from here, so neither needs the other (no cycle).
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from space_docking.errors import ConfigError


@dataclass(frozen=True)
class SpeedSchedule:
    """Desired speed against remaining distance, Eq. (35) and Table 3.

    ``vd(d) = v_max d / e1`` for ``d <= e1``; ``v_max`` for ``e1 < d <= e2``;
    linear from ``v_max`` at ``e2`` to ``v_min`` at ``e_ini``; ``v_min`` beyond.
    Distances [m] or [rad], speeds [m/s] or [rad/s].
    """

    e1: float
    e2: float
    e_ini: float
    v_max: float
    v_min: float

    def __post_init__(self) -> None:
        if not 0.0 < self.e1 <= self.e2 <= self.e_ini:
            raise ConfigError(f"schedule breakpoints ({self.e1}, {self.e2}, {self.e_ini}): "
                              "expected 0 < e1 <= e2 <= e_ini")
        if not 0.0 <= self.v_min <= self.v_max:
            raise ConfigError(f"schedule speeds (v_min={self.v_min}, v_max={self.v_max}): "
                              "expected 0 <= v_min <= v_max")

    @property
    def zero(self) -> bool:
        return self.v_max == 0.0

    def speed(self, d: float) -> float:
        """``vd(d)``."""
        if d <= self.e1:
            return self.v_max * d / self.e1
        if d <= self.e2:
            return self.v_max
        if d <= self.e_ini:
            return self.v_max + (self.v_min - self.v_max) * (d - self.e2) / (self.e_ini - self.e2)
        return self.v_min

    def gain(self, d: float) -> float:
        """``vd(d) / d``, finite as ``d -> 0`` (``v_max / e1`` there)."""
        if d <= self.e1:
            return self.v_max / self.e1
        return self.speed(d) / d

    def integral(self, d: float) -> float:
        """``int_0^d vd(s) ds``: the potential per unit gain [m^2/s]."""
        e1, e2, ei, vM, vm = self.e1, self.e2, self.e_ini, self.v_max, self.v_min
        if d <= e1:
            return 0.5 * vM * d * d / e1
        acc = 0.5 * vM * e1
        if d <= e2:
            return acc + vM * (d - e1)
        acc += vM * (e2 - e1)
        if d <= ei:
            x = d - e2
            return acc + vM * x + 0.5 * (vm - vM) * x * x / (ei - e2)
        acc += 0.5 * (vM + vm) * (ei - e2)
        return acc + vm * (d - ei)


def _sat_potential(dist: float, k: float, limit: float) -> float:
    """Potential whose force is ``k sat(e)``: quadratic inside ``limit``, linear outside."""
    if dist <= limit:
        return 0.5 * k * dist * dist
    return k * (limit * dist - 0.5 * limit * limit)


class LazyInfo(Mapping):
    """A law's internals (errors, V, T, W, ...) computed on first access: a controller
    node publishes the effort first and pays for the rest (the kinetic energy needs the
    inertia) after it, off the loop's critical path. Read-only, like the dict it wraps."""

    __slots__ = ("_fn", "_d")

    def __init__(self, fn: Callable[[], dict[str, float]]):
        self._fn, self._d = fn, None

    def _get(self) -> dict[str, float]:
        if self._d is None:
            self._d, self._fn = self._fn(), None
        return self._d

    def __getitem__(self, key: str) -> float:
        return self._get()[key]

    def __iter__(self):
        return iter(self._get())

    def __len__(self) -> int:
        return len(self._get())

    def __repr__(self) -> str:
        return f"LazyInfo({self._get()!r})"

    # the dict's own views: Mapping's generic ones call __getitem__ per key (a controller
    # node reads every value of every state's internals)
    def keys(self):
        return self._get().keys()

    def values(self):
        return self._get().values()

    def items(self):
        return self._get().items()


def _joint_damping(kn):
    """``Kn`` as an array, or None when absent or all zero (the published laws unchanged)."""
    if kn is None or len(kn) == 0 or not np.any(np.asarray(kn, dtype=float)):
        return None
    return np.asarray(kn, dtype=float)


NULL_SPACE_RCOND = 1e-9
"""Singular values of ``J L^-T`` below this fraction of the largest count as zero (the
fixed-base truss's attitude row is exactly zero: rank 2)."""


def null_space_projector(M: np.ndarray, J: np.ndarray,
                         rcond: float = NULL_SPACE_RCOND) -> np.ndarray:
    """Dynamically consistent null-space projector ``N = I - Jbar J`` (``n x n``).

    ``Jbar = M^-1 J^T (J M^-1 J^T)^+`` with ``M`` the joint-space inertia (``n x n``, SPD;
    M* for a free-floating plant) and ``J`` the task Jacobian (``m x n``, the GJM). ``N``
    projects onto the self-motion ``J N = 0`` along ``M``-orthogonal directions, so that
    ``J M^-1 N^T = 0``: a torque ``N^T x`` gives the task no acceleration.

    Computed without inverting ``J M^-1 J^T`` (singular when ``J`` loses rank): with
    ``M = L L^T`` and ``A = J L^-T``, ``Jbar J = L^-T A^+ A L^T`` and ``A^+ A = V_r V_r^T``
    from the SVD of ``A`` (rank ``r``: singular values above ``rcond`` times the largest).
    """
    L = np.linalg.cholesky(M)
    A = np.linalg.solve(L, J.T).T  # J L^-T
    _, sv, Vt = np.linalg.svd(A, full_matrices=False)
    r = int(np.count_nonzero(sv > rcond * sv[0])) if sv.size and sv[0] > 0.0 else 0
    V = Vt[:r].T
    LT = L.T
    return np.linalg.solve(LT, LT - V @ (V.T @ LT))


def null_space_damping(model, q: np.ndarray, qdot: np.ndarray, J: np.ndarray,
                       kn_null: np.ndarray, M: np.ndarray | None = None) -> np.ndarray:
    """``-N^T Kn_null N qdot`` [N m or N]: damps the self-motion only (``gains.kn_null``).

    Its power is ``-(N qdot)^T Kn_null (N qdot) <= 0`` and ``J M^-1`` of it is zero, ``M``
    being ``model.generalized_inertia(q)`` (M*, Eq. 7, when free-floating) unless given.
    """
    N = null_space_projector(model.generalized_inertia(q) if M is None else M, J)
    return -N.T @ (kn_null * (N @ qdot))


# Controls 1 and 2 on Python floats: for 3 x n matrices numpy's per-call overhead is most
# of the cost (the same sums as the matrix form, to round-off; test_apm.py checks both).
