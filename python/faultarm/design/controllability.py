"""Whether a pair (A, B) is controllable, by a numerically sound test: the orthogonal staircase
form (Van Dooren's controllability staircase) of the pair balanced first.

The rank of the controllability matrix [B, AB, ..., A^(n-1) B] is numerically meaningless for a
stiff or badly scaled model: its columns span many orders of magnitude (paper5 with rotor
inertias of 1e-6 kg m² has ‖A⁹B‖/‖B‖ ≈ 1e16), so a controllable pair reads as rank 5 < 10.
The staircase form reduces (A, B) by orthogonal similarity transformations, one rank decision
(an SVD) per block, each on matrices of the size of A itself, so its rank decisions are
backward stable: it reports the dimension of the controllable subspace and the eigenvalues of
the part the inputs cannot move.

Before it, two steps make the test independent of the units of the states:

1. Entries that are rounding errors of the computation that produced them are set to zero:
   an entry of [A, B] at most ``ROUNDOFF · ε`` times the largest entry of its row or of its
   column (a coupling of 1e-15 where the row's entries are of order 1, as the linearization
   gives for a joint decoupled from the others). Balancing would otherwise scale such an
   entry up until it looked like a coupling.
2. A diagonal similarity of the states and a scaling of the inputs (neither changes
   controllability) balance the matrix [[A, B], [0, 0]] (LAPACK's gebal through
   ``scipy.linalg.matrix_balance``), so that states in very different units (a model scaled
   by 1e6 in some states) do not decide the tolerance.

The tolerance of each rank decision is ``max(n, m) · ε · TOLERANCE_FACTOR · max(‖Ã‖₂, ‖B̃‖₂)``
on the balanced pair (Ã, B̃).

python-control 0.10 offers ``ctrb`` (the controllability matrix) and, with Slycot only, the
staircase of ``ab01od``; this module needs neither.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Factor over max(n, m) · ε · ‖[Ã, B̃]‖ of the rank decisions.
TOLERANCE_FACTOR = 1e3
#: An entry at most ROUNDOFF · ε times the largest of its row or column is a rounding error.
ROUNDOFF = 100.0


@dataclass(frozen=True)
class Controllability:
    """The staircase test of a pair (A, B).

    Attributes
    ----------
    dimension : the dimension of the controllable subspace (n when controllable).
    n : the number of states.
    uncontrollable_eigenvalues : eigenvalues (1/s) of the part the inputs cannot move (empty
        when controllable).
    tolerance : the tolerance of the rank decisions, on the balanced pair.
    """

    dimension: int
    n: int
    uncontrollable_eigenvalues: np.ndarray
    tolerance: float

    @property
    def controllable(self) -> bool:
        return self.dimension == self.n


def _without_roundoff(M: np.ndarray) -> np.ndarray:
    """``M`` with its entries at most ROUNDOFF · ε times the largest of their row or column
    set to zero."""
    a = np.abs(M)
    rows = a.max(axis=1, initial=0.0)
    cols = a.max(axis=0, initial=0.0)
    small = a <= ROUNDOFF * np.finfo(float).eps * np.maximum(rows[:, None], cols[None, :])
    return np.where(small, 0.0, M)


def _balance(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(D⁻¹ A D, D⁻¹ B E) with diagonal D (states) and E (inputs) balancing [[A, B], [0, 0]],
    rounding errors of [A, B] set to zero first."""
    import scipy.linalg  # imported here: scipy.linalg takes about 0.15 s to import

    n, m = B.shape
    AB = _without_roundoff(np.hstack([A, B]))
    A, B = AB[:, :n], AB[:, n:]
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    _, (scale, _) = scipy.linalg.matrix_balance(M, permute=False, separate=True)
    dx, du = scale[:n], scale[n:]
    return A * (dx[None, :] / dx[:, None]), B * (du[None, :] / dx[:, None])


def controllability(A, B) -> Controllability:
    """The staircase test of (A, B): the controllable subspace's dimension, the eigenvalues of
    the part the inputs cannot move (see the module docstring)."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n = A.shape[0]
    if A.shape != (n, n) or B.ndim != 2 or B.shape[0] != n:
        raise ValueError(f"controllability: A must be n x n and B n x m, got {A.shape}, {B.shape}")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        raise ValueError("controllability: A and B must be finite")
    At, Bt = _balance(A, B)
    scale = max(np.linalg.norm(At, 2), np.linalg.norm(Bt, 2) if Bt.size else 0.0)
    tol = max(n, B.shape[1], 1) * np.finfo(float).eps * TOLERANCE_FACTOR * scale
    A1, B1, dim = At, Bt, 0
    while dim < n:
        if B1.size == 0:
            break
        U, s, _ = np.linalg.svd(B1)
        r = int(np.sum(s > tol))
        if r == 0:
            break
        dim += r
        if dim == n:
            break
        T = U.T @ A1 @ U
        B1, A1 = T[r:, :r], T[r:, r:]
    rest = np.linalg.eigvals(A1) if dim < n else np.zeros(0, dtype=complex)
    return Controllability(dim, n, rest, float(tol))


def _modes(eig: np.ndarray) -> str:
    out = []
    for v in sorted(eig, key=lambda z: (z.real, z.imag)):
        out.append(f"{v.real:.4g}" if abs(v.imag) < 1e-12 else f"{v.real:.4g}{v.imag:+.4g}j")
    return ", ".join(out)


def uncontrollable_message(c: Controllability, what: str = "(A, B) is not controllable") -> str:
    """One line: how many states the inputs reach and the modes they cannot move."""
    return (
        f"{what}: the staircase form reaches {c.dimension} of {c.n} states; the modes at "
        f"{_modes(c.uncontrollable_eigenvalues)} (1/s) cannot be moved"
    )


__all__ = [
    "Controllability",
    "controllability",
    "uncontrollable_message",
    "TOLERANCE_FACTOR",
    "ROUNDOFF",
]
