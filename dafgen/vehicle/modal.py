"""Ordering and grouping of vehicle modes (paper Section 6: repeated eigenvalues)."""

import numpy as np

__all__ = ["mode_order", "group_equal"]


def mode_order(lam):
    """Indices sorting eigenvalues by (|Im λ|, |λ|)."""
    return np.lexsort((np.abs(lam), np.abs(lam.imag)))


def group_equal(lam, rtol):
    """Group indices of ``lam`` (already ordered) whose values agree within ``rtol``·|λ|.

    Union–find over all pairs, so the grouping does not depend on the order.
    """
    n = lam.size
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            if abs(lam[i] - lam[j]) <= rtol * max(abs(lam[i]), abs(lam[j])):
                parent[find(j)] = find(i)
    groups = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return sorted(groups.values(), key=lambda g: g[0])
