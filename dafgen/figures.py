"""Helpers for the paper's figures (Section 7): normalized SDOF curves, undamped amplitudes.

Used by the notebooks in ``notebooks/``; everything here is built on the public API
(:func:`dafgen.vehicle.models.sdof`, :meth:`dafgen.Vehicle.pothole`, the generated ``phi``).

Conventions. The paper plots Figs. 3–5 and 8–11 against its |γ| = f0·b/v, in its [0, 2π]
convention γ = λb/(2πv) (Eq. A.1) at |λ| = 2π f0. The library's Φ is on [0, 1], γ = λb/v
(Eq. 11), so the canonical argument is 2π times the paper's: the figures' x axis is
f0·b/v = |γ|/2π (γ of the README and the library) and is labelled so. Every curve is
computed from the physical width b [m] and speed v [m/s], so the shapes of both
conventions share one axis without any rescaling. Units: SI (m, m/s, s, Hz, N, N/m).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

__all__ = ["SdofCurves", "sdof_curves", "undamped_amplitudes", "local_maxima", "figure_dir",
           "save_png"]


class SdofCurves(NamedTuple):
    """Normalized tire force of an SDOF oscillator after a pothole, against f0·b/v = |γ|/2π."""

    gamma_abs: np.ndarray
    """f0·b/v = |γ|/2π [-] (the paper's |γ|, its [0, 2π] convention; γ = λb/v here)."""
    amplitude: np.ndarray
    """f / (k·a) [-]: Fourier coefficient (Eq. 30) over the static force k·a."""
    peak: np.ndarray
    """max_{t ≥ T_p} |F_c(t)| / (k·a) [-]: maximum force after the pothole."""
    peak_time: np.ndarray
    """Time of that maximum after T_p [s] for f0 = 1 Hz (0: at T_p; NaN if undamped)."""


def sdof_curves(shape, gamma_abs, zeta, f0=1.0, k=1.0):
    """Normalized amplitude and maximum force of the SDOF oscillator (Section 7.1).

    Parameters
    ----------
    shape : str or module
        Library shape name or generated DAF module.
    gamma_abs : array_like
        f0·b/v = |γ|/2π [-] (the paper's |γ|), > 0.
    zeta : float
        Damping ratio ζ [-], 0 ≤ ζ, ζ ≠ 1. ζ = 0 uses the undamped result of the paper's
        Remark 1: amplitude = maximum = |Φ(i ω0 b/v)| (canonical [0, 1] Φ).
    f0 : float
        Undamped natural frequency [Hz] (the curves do not depend on it).
    k : float
        Spring stiffness [N/m]; forces are divided by k·a, so the curves do not depend on it.

    Returns
    -------
    SdofCurves
        ``gamma_abs``, ``amplitude``, ``peak`` (each the shape of ``gamma_abs``, [-]) and
        ``peak_time`` [s after T_p, for f0 = 1 Hz].

    Notes
    -----
    The oscillator is :func:`~dafgen.vehicle.models.sdof`; the pothole has depth a = 1 cm at
    10 m/s and width b = x·v/f0 [m] (x = f0·b/v). Both choices cancel in the normalization.
    """
    from dafgen.vehicle import models
    from dafgen.vehicle.response import resolve_shape

    g = np.asarray(gamma_abs, dtype=float)
    if np.any(~np.isfinite(g)) or np.any(g <= 0):
        raise ValueError("gamma_abs = f0·b/v must be finite and > 0")
    mod = resolve_shape(shape)
    if zeta == 0:
        amp = np.abs(mod.phi(2j * np.pi * g))
        return SdofCurves(g, amp, amp.copy(), np.full(g.shape, np.nan))
    depth, speed = 0.01, 10.0
    res = models.sdof(f0, zeta, k).pothole(mod, depth, g * speed / f0, speed)
    scale = k * depth
    return SdofCurves(g, res.amplitude[..., 0, 0] / scale, res.peak[..., 0, 0] / scale,
                      res.peak_time[..., 0, 0] * f0)


def undamped_amplitudes(vehicle, shape, depth, width, speed):
    """Force amplitudes after a pothole of the *undamped* model (C̄ = C_int = 0) [N].

    An independent route (undamped modal analysis, not the state-space runtime): with
    mass-normalized modes K φ_j = ω_j² M φ_j, mode j obeys η'' + ω_j² η = Σ_i w_ij r(vt − l_i),
    w_ij = (φ_jᵀ S_vᵀ K_int)_i, so after the pothole the force at contact i is a harmonic of
    amplitude |a| |(K_int S_v φ_j)_i| |Σ_i' w_i'j e^{iω_j(l_m − l_i')/v}| |Φ(iω_j b/v)| / ω_j².
    Modes with equal ω_j (within 1e-8 relative) are summed before the magnitude (Section 6).

    Parameters
    ----------
    vehicle : dafgen.Vehicle
        Built from matrices (its damping is ignored).
    shape : str or module
        Library shape name or DAF module.
    depth, width, speed : array_like
        Depth a [m], width b [m] and speed v [m/s]; they broadcast.

    Returns
    -------
    frequency_hz : numpy.ndarray
        (p,) undamped frequencies [Hz], equal ones merged.
    amplitude : numpy.ndarray
        broadcast(depth, width, speed).shape + (m, p) [N].
    """
    import scipy.linalg

    from dafgen.vehicle.response import resolve_shape

    mats = vehicle.matrices
    if mats is None:
        raise ValueError("undamped_amplitudes needs the vehicle's matrices")
    mod = resolve_shape(shape)
    S, Ki = mats["contact"], mats["K_int"]
    K = mats["K_free"] + S.T @ Ki @ S
    w2, phi = scipy.linalg.eigh(K, mats["M"])
    if np.any(w2 <= 0):
        raise ValueError("the undamped model has a rigid-body mode (ω = 0): no ground contact")
    omega = np.sqrt(w2)
    groups = _equal_groups(omega)
    force_shape = Ki @ S @ phi  # (m, n): contact force per unit modal coordinate
    weight = (phi.T @ S.T @ Ki).T  # (m, n): w_ij
    lpos = vehicle.axle_positions
    d, b, v = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (depth, width, speed)))
    lag = (lpos[-1] - lpos)[:, None] / v[..., None, None]  # (..., m, 1) [s]
    P = np.sum(weight * np.exp(1j * omega * lag), axis=-2)  # (..., n)
    Phi = mod.phi(1j * omega * (b / v)[..., None])  # (..., n)
    c = force_shape * (P * Phi / omega**2)[..., None, :]  # (..., m, n)
    amp = np.stack([np.abs(np.sum(c[..., g], axis=-1)) for g in groups], axis=-1)
    freq = np.array([omega[g[0]] for g in groups]) / (2 * np.pi)
    return freq, np.abs(d)[..., None, None] * amp


def _equal_groups(omega, rtol=1e-8):
    groups = [[0]]
    for j in range(1, omega.size):
        if omega[j] - omega[groups[-1][0]] <= rtol * omega[j]:
            groups[-1].append(j)
        else:
            groups.append([j])
    return groups


def local_maxima(y):
    """Interior local maxima of a sampled curve.

    Parameters
    ----------
    y : array_like
        (n,) samples.

    Returns
    -------
    numpy.ndarray
        Indices i with y[i−1] < y[i] ≥ y[i+1].
    """
    y = np.asarray(y, dtype=float)
    return np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:])) + 1


def figure_dir(default="../docs/figures"):
    """The folder the notebooks write PNGs to.

    Parameters
    ----------
    default : str
        Used when ``$DAFGEN_FIGURE_DIR`` is not set (relative to the working directory,
        which is ``notebooks/`` when they run).

    Returns
    -------
    pathlib.Path
    """
    return Path(os.environ.get("DAFGEN_FIGURE_DIR", default))


def save_png(fig, name, folder=None):
    """Save ``fig`` as ``folder/name.png``, byte-reproducibly and whole or not at all.

    The PNG carries no matplotlib version and no date (``metadata={"Software": None}``;
    Agg writes no time stamp), so the same figure gives the same bytes on every run. It is
    written to a temporary file in the folder and moved into place (``os.replace``): an
    interrupted run leaves the old file, never half of one.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (saved at 110 dpi).
    name : str
        File name without ``.png``.
    folder : str or os.PathLike, optional
        Default :func:`figure_dir`; created if missing.

    Returns
    -------
    pathlib.Path
        The PNG written.
    """
    import tempfile

    folder = figure_dir() if folder is None else Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.png"
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".png.tmp")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110, format="png", metadata={"Software": None})
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path
