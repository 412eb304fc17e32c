"""How the road march (:mod:`dafgen.road.road_event`) is checked: its error bound, the spot
check against ``phi_partial``, and the refusal of a NaN or inf Φ.

**Error bound instead of spot checks.** Writing e^{z(1−x)} = Σ_k z^k (1−x)^k/k! (z = γδ,
|z| ≤ π/4), the rule's error on a step is Σ_k z^k/k!·e_k with the speed-independent moment
errors e_k = ∫₀¹ g(x)(1−x)^k dx − Σ_m w_m g(x_m)(1−x_m)^k, g(x) = r̃(s + δx), computed once
per step (reference by 20- and 24-point Gauss–Legendre, their difference added) for
k ≤ 16, the rest bounded by 2 max|g| |z|^17 e^{|z|}/17!. |e^{γδ}| ≤ 1, so the error of Φ
anywhere on a pair's passage is at most |z| Σ_steps (that bound), evaluated per speed and
mode. Where it exceeds 1e-12 of the largest |Φ| of the pair's passage (the tolerance of the
general engine's check), or where the marched Φ(γ, 1) differs from ``phi`` by more than
that, the case is recomputed by :class:`WholeEvent` (never seen on the library shapes).

:func:`spot_check` is the general engine's test of a marched segment (where the bound does
not prove it); :func:`_refuse_marched` raises the one-line error of
:func:`dafgen.vehicle.event_phi.check_phi_finite` for the first marched sample whose Φ is
NaN or inf (never a skipped value). :func:`_moment_bound` computes the speed-independent
data of a pair's steps (the moment errors e_k, k ≤ ``_K``, and the tail's factor);
:func:`_poly_bound` evaluates the bound for |z| of every speed and mode.
"""

from __future__ import annotations

import numpy as np

from dafgen.vehicle.event import _GL_1X, _GL_W, _MARCH_TOL
from dafgen.vehicle.event_phi import check_phi_finite

__all__ = ["spot_check"]

_K = 16  # moments of the march's error bound (module docstring)
_REF = [np.polynomial.legendre.leggauss(n) for n in (20, 24)]
_REF = [(0.5 * (x + 1.0), 0.5 * w) for x, w in _REF]
_EPS = np.finfo(float).eps


def _moment_bound(mod, s0, delta, R):
    """Speed-independent data of the march's error bound on the steps [s0, s0 + δ] (module
    docstring): (K+2,) = Σ_steps |e_k| for k = 0…K and the last entry Σ_steps 2 max|g|."""
    ks = np.arange(_K + 1)
    refs = []
    for x, w in _REF:
        g = np.asarray(mod.shape(s0[:, None] + delta * x), dtype=float)  # (n, R)
        refs.append((g * w) @ ((1.0 - x)[:, None] ** ks))  # (n, K+1)
    rule = (R * _GL_W) @ (_GL_1X[:, None] ** ks)
    e = np.abs(refs[1] - rule) + np.abs(refs[1] - refs[0])
    gmax = np.max(np.abs(g), axis=1)  # (the 24 reference nodes)
    e += 4 * _EPS * gmax[:, None]
    return np.r_[np.sum(e, axis=0), 2.0 * np.sum(gmax)]


def _poly_bound(mom, az):
    """Σ_k |z|^k/k! · mom[k] + mom[-1]·|z|^(K+1) e^{|z|}/(K+1)! for |z| (any shape)."""
    out = np.zeros(np.shape(az))
    term = np.ones(np.shape(az))
    for k in range(_K + 1):
        out += term * mom[k]
        term = term * az / (k + 1)
    out += mom[-1] * term * np.exp(az)
    return out


def spot_check(mod, f, cs, pr, cnt, ph0, inc, Ep, ph_end, big, exact):
    """The general engine's test of a marched segment for cases ``cs``: Φ at the middle
    sample (from the recurrence's powers) and at the end against phi_partial (``exact``
    = phi at s = 1, rows of cs), to _MARCH_TOL of the largest |Φ| (per mode). Returns (ok (k,),
    the exact Φ at the end (k, p))."""
    jm = (cnt - 1) // 2
    ph_mid = Ep[jm - 1] * ph0 + inc[jm - 1]
    if jm > 1:
        ph_mid += np.einsum("jcp,jcp->cp", Ep[jm - 2::-1], inc[:jm - 1])
    gam = f["gamma"][cs]
    s_mid = pr["sa"] + (pr["sb"] - pr["sa"]) * jm / (cnt - 1)
    ex_mid = np.asarray(mod.phi_partial(gam, np.full((cs.size, 1), s_mid)), complex)
    check_phi_finite(mod, ex_mid, gam, np.full(cs.size, s_mid))
    ex_end = exact if exact is not None else np.asarray(
        mod.phi_partial(gam, np.full((cs.size, 1), pr["sb"])), complex)
    check_phi_finite(mod, ex_end, gam, np.full(cs.size, pr["sb"]))
    scale = np.maximum(big, np.maximum(np.abs(ex_mid), np.abs(ex_end)))
    dev = np.maximum(np.abs(ph_mid - ex_mid), np.abs(ph_end - ex_end))
    return np.all(dev <= _MARCH_TOL * scale, axis=1), ex_end


def _refuse_marched(mod, inc, ph0, Ep, gam, pr, cnt):
    """Raise the one-line ValueError of :func:`dafgen.vehicle.event_phi.check_phi_finite`
    for the first sample of a marched segment whose Φ is NaN or inf (γ and s named)."""
    ph = ph0.copy()
    for j in range(cnt - 1):
        ph = Ep[0] * ph + inc[j]
        s = pr["sa"] + (pr["sb"] - pr["sa"]) * (j + 1) / (cnt - 1)
        check_phi_finite(mod, ph, gam, np.full(ph.shape[0], s), what="marched phi_partial")
    check_phi_finite(mod, ph, gam, np.full(ph.shape[0], pr["sb"]), what="marched phi_partial")
    raise ValueError(f"{mod!r}: the marched Φ is not finite")  # (not reached)
