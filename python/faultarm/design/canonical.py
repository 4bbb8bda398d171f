"""Luenberger's controllability canonical form of a pair (A, B) and its transformation T_c."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from faultarm.errors import DesignError


@dataclass(frozen=True)
class CanonicalForm:
    """Luenberger controllability canonical form: A_c = T A T⁻¹, B_c = T B, C_c = C T⁻¹.

    ``indices`` are the controllability indices μ_i (one block of size μ_i per input); in
    block i every row but the last is a shift (a unit vector), and B_c is zero outside the
    last row of each block.
    """

    T: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    indices: tuple[int, ...]


def controllability_form(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, tol: float = 1e-10
) -> CanonicalForm:
    """Luenberger's controllability canonical form of (A, B) and its transformation T_c.

    Raises
    ------
    DesignError
        if (A, B) is not controllable.
    """
    nx, nu = B.shape
    # Luenberger's column selection: b1, b2, ..., A b1, A b2, ... keeping independent ones
    chosen: list[tuple[int, int]] = []
    cols: list[np.ndarray] = []
    blocked = [False] * nu
    power = 0
    Ak_B = B.copy()
    while len(cols) < nx and power <= nx:
        for i in range(nu):
            if blocked[i]:
                continue
            cand = np.column_stack([*cols, Ak_B[:, i]])
            if np.linalg.matrix_rank(cand, tol=tol * max(1.0, np.abs(cand).max())) > len(cols):
                cols.append(Ak_B[:, i])
                chosen.append((i, power))
            else:
                blocked[i] = True
            if len(cols) == nx:
                break
        Ak_B = A @ Ak_B
        power += 1
    if len(cols) < nx:
        raise DesignError(
            f"(A, B) is not controllable: the controllability matrix has rank {len(cols)} < {nx}"
        )
    mu = [sum(1 for (i, _) in chosen if i == k) for k in range(nu)]
    # reorder: block per input, powers ascending
    P = np.column_stack(
        [np.linalg.matrix_power(A, p) @ B[:, i] for i in range(nu) for p in range(mu[i])]
    )
    Pinv = np.linalg.inv(P)
    rows = []
    sigma = 0
    for i in range(nu):
        if mu[i] == 0:
            continue
        sigma += mu[i]
        qi = Pinv[sigma - 1]
        for p in range(mu[i]):
            rows.append(qi @ np.linalg.matrix_power(A, p))
    T = np.array(rows)
    Tinv = np.linalg.inv(T)
    return CanonicalForm(
        T=T, A=T @ A @ Tinv, B=T @ B, C=C @ Tinv, indices=tuple(m for m in mu if m)
    )
