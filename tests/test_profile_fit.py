"""Profile.fit: the best library shape with depth, width and start by least squares."""

import sys
from pathlib import Path

import numpy as np
import pytest

from dafgen import daf
from dafgen.road.profile import Profile

sys.path.insert(0, str(Path(__file__).parent))  # event_standin


def synthetic(shape, start, width, depth, noise=0.0, level=0.0, seed=0, dx=0.01, L=5.0):
    rng = np.random.default_rng(seed)
    x = np.arange(0.0, L + dx / 2, dx)
    u = daf(shape).shape((x - start) / width)
    return Profile.from_samples(x, level - depth * u + rng.normal(0, noise, x.size) if noise
                                else level - depth * u)


@pytest.mark.parametrize("shape", ["cosine", "trapezoid", "poly2"])
def test_exact_model_is_recovered(shape):
    p = synthetic(shape, 2.013, 0.637, 0.025, level=0.004)
    f = p.fit(shapes=["cosine", "trapezoid", "poly2", "triangle"])
    # measured: parameters to ≤ 1.5e-8 relative, rms ≤ 1.3e-10 m (the refinement's tolerance)
    assert f.shape == shape
    assert f.start == pytest.approx(2.013, abs=1e-7)
    assert f.width == pytest.approx(0.637, rel=1e-7)
    assert f.depth == pytest.approx(0.025, rel=1e-7)
    assert f.best.baseline[0] == pytest.approx(0.004, abs=1e-9)
    assert f.rms < 1e-8
    assert [g.rms for g in f.ranking] == sorted(g.rms for g in f.ranking)


def test_noisy_pothole_on_a_grade():
    """0.5 mm noise and a 0.2 % grade: the linear baseline keeps the fit unbiased."""
    rng = np.random.default_rng(1)
    x = np.arange(0.0, 4.0, 0.01)
    u = daf("cosine").shape((x - 1.5) / 0.6)
    p = Profile.from_samples(x, 0.002 * x - 0.03 * u + rng.normal(0, 5e-4, x.size))
    f = p.fit(shapes=["cosine", "triangle", "half_sine"], baseline="linear")
    assert f.shape == "cosine"
    assert f.start == pytest.approx(1.5, abs=0.01)
    assert f.width == pytest.approx(0.6, rel=0.02)
    assert f.depth == pytest.approx(0.03, rel=0.02)
    assert f.best.baseline[1] == pytest.approx(0.002, rel=0.05)
    assert 4e-4 < f.rms < 6e-4  # the residual is the noise
    g = p.fit(shapes=["cosine"], baseline="constant")
    assert g.rms > f.rms


def test_example_profile_fit():
    prof = Profile.read(Path(__file__).resolve().parents[1] / "examples" / "profiles" /
                        "pothole_iso_ab.csv")
    f = prof.fit(window=(38.5, 42.5))
    assert 39.85 < f.start < 40.05 and 0.7 < f.width < 0.95 and 0.03 < f.depth < 0.04
    assert f.relative_rms < 0.1
    assert "trapezoid" in f.summary()


def test_fit_bad_input():
    p = synthetic("cosine", 1.0, 0.5, 0.01)
    with pytest.raises(ValueError, match="baseline must be"):
        p.fit(baseline="quadratic")
    with pytest.raises(ValueError, match="window must be"):
        p.fit(window=(3.0, 1.0))
    with pytest.raises(ValueError, match="holds 2 samples; at least 8"):
        p.fit(window=(1.0, 1.015))
    with pytest.raises(ValueError, match="unknown shape"):
        p.fit(shapes=["nope"])


def test_compare_forces_of_the_fit():
    """A cosine pothole sampled every 1 cm and its exact fit give the same event peaks to
    the interpolation error (first order in the spacing during the passage: the point
    contact's C_int·ṙ sees the chord slopes; measured 0.4–1.5 % at 5–25 m/s)."""
    from event_standin import event_module

    from dafgen import models

    qc = models.quarter_car()
    p = synthetic("cosine", 1.0, 0.5, 0.02, L=3.0)
    f = p.fit(shapes=[event_module("cosine")])
    d = f.compare_forces(qc, np.array([5.0, 12.0, 25.0]))
    assert d["profile_peak"].shape == (3, 1)
    assert np.max(np.abs(d["relative_difference"])) < 0.02


@pytest.mark.parametrize("baseline", ["constant", "linear"])
def test_scan_of_a_step_shape_is_the_least_squares_fit(baseline):
    """For a shape that ends at another level the scan counts u = END_LEVEL on every sample
    after the feature: its residual sum of squares equals a direct lstsq at each start."""
    from dafgen.road.fit import _scan

    rng = np.random.default_rng(2)
    x = np.sort(rng.uniform(0.0, 10.0, 400))
    z = rng.normal(0.0, 1e-3, x.size)
    xc = x - x.mean()
    mod = daf("settlement")
    starts = np.array([0.5, 3.3, 6.0, 8.7])
    b = 1.7
    rss, _ = _scan(x, xc, z, mod, b, starts, baseline == "linear")
    for s, got in zip(starts, rss):
        u = np.clip((x - s) / b, 0.0, 1.0)
        u = 3 * u**2 - 2 * u**3          # written here, not from the module
        cols = [np.ones_like(x), u] if baseline == "constant" else [np.ones_like(x), xc, u]
        A = np.stack(cols, axis=1)
        theta = np.linalg.lstsq(A, z, rcond=None)[0]
        want = float(np.sum((A @ theta - z) ** 2))
        assert abs(got - want) <= 1e-9 * want


@pytest.mark.parametrize("name,x0,b,depth", [("settlement", 6.0, 5.0, 0.03),
                                             ("ramp", 9.0, 0.4, -0.015)])
def test_step_shapes_are_recovered(name, x0, b, depth):
    x = np.arange(0.0, 20.0, 0.025)
    u = np.clip((x - x0) / b, 0.0, 1.0)
    r = u if name == "ramp" else 3 * u**2 - 2 * u**3
    exact = Profile.from_samples(x, 0.002 - depth * r).fit(shapes=[name]).best
    assert abs(exact.start - x0) < 1e-6 and abs(exact.width - b) < 1e-6
    assert abs(exact.depth - depth) < 1e-8 and exact.rms < 1e-9
    noisy = Profile.from_samples(x, 0.002 - depth * r + np.random.default_rng(1).normal(
        0.0, 3e-4, x.size)).fit()
    assert noisy.best.shape == name
    assert abs(noisy.best.depth - depth) < 0.02 * abs(depth) and noisy.best.rms < 3.3e-4
