"""The runtime guard of issue 20: a non-finite Φ or partial Φ from a shape module inside
an engine raises a one-line ValueError naming the shape, γ and s; it is never skipped.

The shape ``tests/nan_shape.py`` is a test input (a cosine pothole with an exact Φ whose
phi_partial is NaN for |γ| > 5 and s > 0.6), not a mock of the engine."""

from __future__ import annotations

import sys
import types
from pathlib import Path

import mpmath
import numpy as np
import pytest

from dafgen import Profile, daf, models

sys.path.insert(0, str(Path(__file__).parent))
import nan_shape  # noqa: E402


def _fresh(gamma_bad=nan_shape.GAMMA_BAD, s_bad=nan_shape.S_BAD, **attrs):
    """A copy of the NaN shape module with other NaN thresholds or attributes."""
    mod = types.ModuleType("nan_cosine_copy")
    mod.__dict__.update({k: v for k, v in vars(nan_shape).items() if not k.startswith("__")})

    def phi_partial(gamma, s):
        out = nan_shape._partial(gamma, s)
        bad = (np.abs(np.asarray(gamma)) > gamma_bad) & (np.asarray(s, dtype=float) > s_bad)
        return np.where(bad, np.nan + 0j, out)

    mod.phi_partial = phi_partial
    mod.__dict__.update(attrs)
    return mod


def test_the_test_shape_is_exact_where_finite():
    g, s = -0.7 + 3.1j, 0.4
    ref = complex(mpmath.quad(lambda x: g * mpmath.exp(g * (s - x)) * 0.5
                              * (1 - mpmath.cos(2 * mpmath.pi * x)), [0, s]))
    assert abs(complex(nan_shape.phi_partial(g, s)) - ref) <= 1e-14 * abs(ref)
    assert np.isnan(nan_shape.phi_partial(10.0j, 0.7))


def test_nan_partial_phi_raises_naming_shape_gamma_and_s():
    qc = models.quarter_car()
    res = qc.pothole(nan_shape, 0.02, 1.0, np.array([10.0]))  # |γ| of the fast mode ≈ 8.9
    for get in (lambda: res.event_peak, lambda: res.force(np.linspace(0, 0.2, 50)),
                lambda: res.history(n=20)):
        with pytest.raises(ValueError) as exc:
            get()
        msg = str(exc.value)
        assert msg.startswith("nan_cosine: phi_partial(γ=") and ", s=" in msg
        assert "is NaN" in msg and "\n" not in msg
        s_bad = float(msg.split(", s=")[1].split(")")[0])
        assert s_bad > nan_shape.S_BAD
        assert "width b = 1 m, speed v = 10 m/s" in msg


def test_finite_where_the_shape_is_finite_and_equal_to_the_library_cosine():
    qc = models.quarter_car()
    speeds = np.array([20.0, 30.0])  # |γ| ≤ 84 · 0.5/20 = 2.1 < 5: no NaN anywhere
    got = qc.pothole(nan_shape, 0.02, 0.5, speeds)
    ref = qc.pothole("cosine", 0.02, 0.5, speeds)
    assert np.allclose(got.event_peak, ref.event_peak, rtol=1e-12, atol=0)


def test_the_march_route_and_several_contacts_are_guarded_too():
    hc = models.half_car()
    mod = _fresh(0.0, 0.0, EVENT_MARCH=True)  # NaN wherever 0 < s (phi_partial only)
    with pytest.raises(ValueError, match=r"^nan_cosine: phi_partial\(γ=.*, s="):
        _ = hc.pothole(mod, 0.02, 1.0, np.array([10.0])).event_peak


def test_nan_phi_raises_in_the_after_passage_harmonics():
    mod = _fresh(phi=lambda g: np.full(np.shape(g), np.nan + 0j))
    with pytest.raises(ValueError, match=r"^nan_cosine: phi\(γ=.*\) is NaN.*width b = 1 m"):
        models.quarter_car().pothole(mod, 0.02, 1.0, np.array([10.0]))


@pytest.mark.slow
def test_issue_20_reproducer_never_gives_nan():
    """quarter_car over a 10 m circular arc at 0.02 m/s with a 0.25 m footprint returned
    NaN at 67 of 200 times and an event peak 17 % low. It must raise (the arc's partial
    DAF is NaN there), or, once the arc is fixed, be finite and match the 200,001-point
    sampled arc through the profile engine (10.288 N; that reference converges slowly,
    h^~1.2 from the √ ends: 20,001 points give 10.42, 50,001 give 10.32, so ~0.2 % here)."""
    qc = models.quarter_car()
    try:
        res = qc.pothole("circular_arc", 0.01, 10.0, np.array([0.02]), footprint=0.25)
        peak = float(np.ravel(res.event_peak)[0])
        F = res.force(np.linspace(0.0, float(np.ravel(res.passage_time)[0]), 200))
    except ValueError as exc:
        assert str(exc).startswith("circular_arc") and "phi_partial(γ=" in str(exc)
        return
    assert np.all(np.isfinite(F)) and np.isfinite(peak)
    arc = daf("circular_arc")
    x = np.linspace(0.0, 10.0, 200_001)
    prof = Profile.from_samples(x, -0.01 * np.asarray(arc.shape(x / 10.0)))
    ref = float(np.ravel(qc.traverse(prof, np.array([0.02]), footprint=0.25).event_peak)[0])
    assert peak == pytest.approx(ref, rel=5e-3)
