"""The regressor W of eq. 5.15 (the bounded form as printed, ``bounded_printed``), a leaf
module: the law (:mod:`thesis_ctl.controllers.bounded_printed`) and its gain design
(:func:`thesis_ctl.tuning.design.bounded_printed_gains`) both use it."""

from __future__ import annotations

import numpy as np

__all__ = ["printed_regressor"]


def _columns(n: int) -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
    """The parameter entries of 5.15 for n joints: M_ij (i ≤ j) row by row, then C_ij."""
    m_idx = [(i, j) for i in range(n) for j in range(i, n)]
    c_idx = [(i, j) for i in range(n) for j in range(n)]
    return m_idx, c_idx


def printed_regressor(rd: np.ndarray, rdd: np.ndarray, v_lam_norm: float) -> np.ndarray:
    """W(‖q̇ − λe‖, ṙ, r̈) of eq. 5.15, extended to n joints, shape (n, n(n+1)/2 + n²).

    Column M_ij (i ≤ j) has r̈_j in row i and r̈_i in row j; column C_ij has ṙ_j in row i;
    the last column (C_nn) carries ‖q̇ − λe‖ in row n, as 5.15 prints for n = 2:

        W = [[r̈1, r̈2, 0,   ṙ1, ṙ2, 0,  0         ],
             [0,   r̈1, r̈2, 0,  0,  ṙ1, ‖q̇ − λe‖]].
    """
    n = rd.shape[0]
    m_idx, c_idx = _columns(n)
    W = np.zeros((n, len(m_idx) + len(c_idx)))
    for k, (i, j) in enumerate(m_idx):
        W[i, k] = rdd[j]
        if i != j:
            W[j, k] = rdd[i]
    off = len(m_idx)
    for k, (i, j) in enumerate(c_idx):
        W[i, off + k] = rd[j]
    W[n - 1, -1] = v_lam_norm
    return W
