"""The exponential-integrator functions φ₁, φ₂, φ₃ of the exact profile formulas.

    φ₁(z) = (e^z − 1)/z,   φ₂(z) = (e^z − 1 − z)/z²,   φ₃(z) = (e^z − 1 − z − z²/2)/z³,

for complex z of any shape. Near z = 0 the quotients cancel, so a Taylor series Σ_j z^j/(j+k)!
is used there (|z| < 1, or < 1/2 for z·φ₂); beyond, the closed form from ``expm1``. Every
function here is pure numpy on arrays: no profile, no road, no vehicle. Users:
:mod:`dafgen.road.piecewise_phi` (Φ of a piecewise-polynomial profile, segment by segment)
and :mod:`dafgen.road.profile_event` (the modal march over the profile nodes, step by step).

Accuracy: the series have normwise error ≤ a few ε where they are used; the closed forms
lose at most a factor ~3 to cancellation at the switch radius. Where e^z overflows
(Re z ≳ 709) the closed forms give ±inf or NaN; the callers check their results.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["phi1_phi2", "z_phi2", "z_phi3"]

_SERIES_RADIUS = 1.0
_SERIES_TERMS = 19  # 1/(19 + 2)! < 2e-20: below rounding for |z| < 1


def _series_coefficients(k):
    # φ_k(z) = Σ_j z^j / (j + k)!, highest power first for Horner.
    return [1.0 / math.factorial(j + k) for j in range(_SERIES_TERMS, -1, -1)]


_C1 = _series_coefficients(1)
_C2 = _series_coefficients(2)
# φ₂ for |z| < 1/2: 0.5**15/17! < 1e-19
_C2S = [1.0 / math.factorial(j + 2) for j in range(15, -1, -1)]
_C3S = [1.0 / math.factorial(j + 3) for j in range(17, -1, -1)]


def phi1_phi2(z):
    """φ₁(z) = (e^z − 1)/z and φ₂(z) = (e^z − 1 − z)/z² for complex z (any shape).

    Series Σ z^j/(j+k)! for |z| < 1 (normwise error ≤ a few ε there); for |z| ≥ 1,
    φ₁ = expm1(z)/z and φ₂ = (φ₁ − 1)/z, whose cancellation is at most a factor ~3 at
    |z| = 1. φ₁(0) = 1, φ₂(0) = 1/2 exactly.

    Parameters
    ----------
    z : array_like of complex
        Arguments, any shape.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        φ₁(z) and φ₂(z), complex arrays of z's shape.
    """
    z = np.asarray(z, dtype=complex)
    p1 = np.empty(z.shape, dtype=complex)
    p2 = np.empty(z.shape, dtype=complex)
    small = np.abs(z) < _SERIES_RADIUS
    if small.all():
        zs = z
        sel = None
    else:
        sel = small
        zs = z[small]
    if zs.size:
        a = np.full(zs.shape, _C1[0], dtype=complex)
        b = np.full(zs.shape, _C2[0], dtype=complex)
        for c1, c2 in zip(_C1[1:], _C2[1:]):
            a *= zs
            a += c1
            b *= zs
            b += c2
        if sel is None:
            p1[...] = a
            p2[...] = b
        else:
            p1[sel] = a
            p2[sel] = b
    if sel is not None:
        big = ~small
        zb = z[big]
        with np.errstate(over="ignore", invalid="ignore"):
            q1 = np.expm1(zb) / zb
            p1[big] = q1
            p2[big] = (q1 - 1.0) / zb
    return p1, p2


def z_phi2(z, E):
    """z·φ₂(z) = (e^z − 1 − z)/z, given E = expm1(z).

    Series for |z| < 1/2, else E/z − 1.

    Parameters
    ----------
    z : numpy.ndarray of complex
        Arguments (a segment's γh, or a step's λΔ).
    E : numpy.ndarray of complex
        expm1(z), the same shape (the caller has it already).

    Returns
    -------
    numpy.ndarray
        z·φ₂(z), complex, z's shape.
    """
    small = np.abs(z) < 0.5
    if small.all():  # the usual case inside a profile segment: no gathers
        b = np.full(z.shape, _C2S[0], dtype=complex)
        for c in _C2S[1:]:
            b *= z
            b += c
        b *= z
        return b
    out = np.empty(z.shape, dtype=complex)
    zs = z[small]
    if zs.size:
        b = np.full(zs.shape, _C2S[0], dtype=complex)
        for c in _C2S[1:]:
            b *= zs
            b += c
        out[small] = zs * b
    big = ~small
    with np.errstate(over="ignore", invalid="ignore"):
        out[big] = E[big] / z[big] - 1.0
    return out


def z_phi3(z, zp2):
    """2·z·φ₃(z) = 2(e^z − 1 − z − z²/2)/z², given zp2 = z·φ₂(z).

    Series for |z| < 1, else 2(zp2/z − 1/2). (The term of a quadratic piece: a moving
    average's segment, or a step of the march over one.)

    Parameters
    ----------
    z : numpy.ndarray of complex
        Arguments.
    zp2 : numpy.ndarray of complex
        z·φ₂(z) (from :func:`z_phi2`), the same shape.

    Returns
    -------
    numpy.ndarray
        2·z·φ₃(z), complex, z's shape.
    """
    out = np.zeros(z.shape, dtype=complex)
    small = np.abs(z) < 1.0
    zs = z[small]
    if zs.size:
        b = np.full(zs.shape, _C3S[0], dtype=complex)
        for c in _C3S[1:]:
            b *= zs
            b += c
        out[small] = 2.0 * zs * b
    big = ~small
    if big.any():
        with np.errstate(over="ignore", invalid="ignore"):
            out[big] = 2.0 * (zp2[big] / z[big] - 0.5)
    return out
