"""The stress set of γ values on which every library Φ is checked (issue 2, §3 and §7)."""

import numpy as np


def stress_points(removable=(), radii=(), seed=0, n=1200):
    """γ values: log-uniform |γ| over the closed left half-plane (1e-14 ≤ |γ| ≤ 1e4), the
    imaginary axis (|γ| up to 1e150), the strip 0 ≤ Re γ ≤ 3, points 1e-14…1e-2 from each
    removable point (and 0), and points just inside/outside every branch boundary."""
    rng = np.random.default_rng(seed)
    a = 10 ** rng.uniform(-14, 4, n)
    th = rng.uniform(np.pi / 2, 3 * np.pi / 2, n)
    pts = [a * np.exp(1j * th)]
    pts.append(np.array([-1e4, -1e4 + 0j, -1e3, -100.0, -3.0, -1e-8]))   # real axis
    y = 10 ** rng.uniform(-14, 150, 150)
    pts += [1j * y, -1j * y]
    y = 10 ** rng.uniform(-3, 4, 300)
    pts.append(rng.uniform(0, 3, 300) + 1j * y * rng.choice([-1, 1], 300))
    pts.append(np.array([0j, *removable], dtype=complex))          # at each removable point
    for p in [0j, *removable]:
        d = 10 ** rng.uniform(-14, -2, 50)
        pts.append(p + d * np.exp(1j * rng.uniform(0, 2 * np.pi, 50)))
    for c, r in radii:
        f = 1 + rng.choice([-1, 1], 40) * 10 ** rng.uniform(-12, -3, 40)
        pts.append(c + r * f * np.exp(1j * rng.uniform(0, 2 * np.pi, 40)))
    z = np.concatenate(pts)
    return z[z.real <= 3.0]
