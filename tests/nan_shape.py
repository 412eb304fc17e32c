"""A test input for the runtime guard (issue 20): the cosine pothole r̃ = (1 − cos 2πξ)/2
with an exact, closed-form Φ, whose phi_partial returns NaN wherever |γ| > GAMMA_BAD and
s > S_BAD (like the circular arc's left-half-plane defect). Not a mock of the engine: a
shape module with everything the whole-event engine needs."""

import numpy as np

NAME = "nan_cosine"
BREAKPOINTS = (0.0, 1.0)
END_LEVEL = 0.0
EVENT_MARCH = False
GAMMA_BAD = 5.0
S_BAD = 0.6


def shape(xi):
    return 0.5 * (1.0 - np.cos(2 * np.pi * np.asarray(xi, dtype=float)))


def slope(xi):
    return np.pi * np.sin(2 * np.pi * np.asarray(xi, dtype=float))


def _partial(gamma, s):
    # Φ(γ, s) = γ ∫₀^s e^{γ(s−ξ)} r̃(ξ) dξ in closed form (w = 2π)
    g = np.asarray(gamma, dtype=complex)
    s = np.asarray(s, dtype=float)
    w = 2 * np.pi
    e = np.exp(g * s)
    half = 0.5 * (e - 1.0)
    # γ ∫₀^s e^{γ(s−ξ)} cos(wξ) dξ = γ (γ e^{γs} − γ cos ws + w sin ws)/(γ² + w²)
    cos_part = g * (g * e - g * np.cos(w * s) + w * np.sin(w * s)) / (g * g + w * w)
    return half - 0.5 * cos_part


def phi_partial(gamma, s):
    out = _partial(gamma, s)
    bad = (np.abs(np.asarray(gamma)) > GAMMA_BAD) & (np.asarray(s, dtype=float) > S_BAD)
    return np.where(bad, np.nan + 0j, out)


def phi(gamma):
    return _partial(gamma, 1.0)
