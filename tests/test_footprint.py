"""Tire footprint on library shapes (issue 10 item 4): dafgen.road.footprint.MovingAverage.

References that share no code with the module under test: the moving average and its Φ by
mpmath quadrature (nested, 20 digits) of the generated shape() (itself checked against the
shape's source expression before the module was written), and the forces by DOP853
integration of Eq. (1) (dafgen.simulate) over a road whose averaged height comes from scipy's
adaptive quadrature (QUADPACK). Units SI; F positive when the tire unloads.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from dafgen import models
from dafgen.library import daf
from dafgen.road.footprint import MovingAverage
from dafgen.road.road import Road, traverse
from dafgen.vehicle.simulation import simulate

EPS = np.finfo(float).eps
SHAPES = ["cosine", "half_sine", "trapezoid", "triangle", "sin4", "poly4", "gaussian",
          "circular_arc", "ramp", "settlement"]


def _rbar_mp(mod, c, xi):
    """r̄(ξ) = (1/c) ∫_{ξ−c/2}^{ξ+c/2} r̃_ext by mpmath, split at the shape's breakpoints."""
    E = float(mod.END_LEVEL)
    a, b = xi - c / 2, xi + c / 2
    total = mp.mpf(E) * max(b - max(a, 1.0), 0.0)
    lo, hi = max(a, 0.0), min(b, 1.0)
    if hi > lo:
        pts = [lo] + [float(x) for x in mod.BREAKPOINTS if lo < x < hi] + [hi]
        total += mp.quad(lambda u: mp.mpf(float(mod.shape(float(u)))), pts)
    return total / c


@pytest.mark.parametrize("name", SHAPES)
@pytest.mark.parametrize("c", [0.05, 0.4, 1.7])
def test_moving_average_against_mpmath(name, c):
    mod = daf(name)
    ma = MovingAverage(mod, c)
    eta = np.r_[0.0, np.linspace(0, 1, 41)[1:-1], 1.0, ma.BREAKPOINTS]
    got = ma.shape(eta)
    mp.mp.dps = 20
    ref = np.array([float(_rbar_mp(mod, c, -c / 2 + e * (1 + c))) for e in eta])
    # η = 1 exactly: the window lies wholly after the shape, r̄ = END_LEVEL (the float
    # window above rounds its ends: E·(b − a)/c is off by ~ε/c there)
    ref[eta == 1.0] = mod.END_LEVEL
    assert np.max(np.abs(got - ref)) <= 4 * EPS, np.max(np.abs(got - ref))
    assert ma.shape(0.0) == 0.0 and abs(ma.shape(1.0) - mod.END_LEVEL) <= 4 * EPS
    # the slope is the exact derivative of r̄ (central differences of the mpmath r̄)
    h = 1e-5
    for e in (0.13, 0.37, 0.61, 0.88):
        xi = -c / 2 + e * (1 + c)
        if min(abs(xi + d - k) for d in (-c / 2, c / 2) for k in (0.0, 1.0)) < 0.02:
            continue  # a window end near an end of an arc: r̃′ unbounded there, FD inexact
        fd = float((_rbar_mp(mod, c, xi + h) - _rbar_mp(mod, c, xi - h)) / (2 * h)) * (1 + c)
        assert abs(ma.slope(e) - fd) <= 1e-7 * (1 + c) / c, (e, ma.slope(e), fd)


@pytest.mark.parametrize("name", ["cosine", "trapezoid", "gaussian", "circular_arc"])
def test_phi_partial_of_the_average_against_nested_mpmath(name):
    mod = daf(name)
    c = 0.35
    ma = MovingAverage(mod, c)
    mp.mp.dps = 20
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(6):
        g1 = 10 ** rng.uniform(-1, 1.3) * np.exp(1j * rng.uniform(np.pi / 2, 1.5 * np.pi))
        eta = rng.uniform(0.05, 1.0)
        gam = g1 / (1 + c)
        sigma = -c / 2 + eta * (1 + c)
        nodes = sorted({-c / 2, sigma, *[float(b) + d for b in mod.BREAKPOINTS
                                          for d in (-c / 2, c / 2)
                                          if -c / 2 < float(b) + d < sigma]})
        ref = complex(mp.mpc(gam) * mp.quad(
            lambda x, g=gam, sg=sigma: mp.exp(mp.mpc(g) * (sg - x)) * _rbar_mp(mod, c, float(x)),
            nodes))
        got = complex(ma.phi_partial(g1, eta))
        scale = max(1.0, abs(ref))
        worst = max(worst, abs(got - ref) / scale)
    assert worst <= 1e-13, worst


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(SHAPES), st.floats(0.01, 3.0),
       st.floats(1e-3, 50.0), st.floats(np.pi / 2, 1.5 * np.pi))
def test_end_of_partial_is_phi_and_the_sinh_factor(name, c, r, angle):
    """Φ̄(γ', 1) = Φ̄(γ'), and after the passage each harmonic is the point contact's times
    e^{γc/2} sinh(γc/2)/(γc/2) (γ = γ'/(1 + c)): Φ̄ + E = (Φ + E)·that, Φ̄(γ', 0) = 0."""
    mod = daf(name)
    ma = MovingAverage(mod, c)
    g1 = r * np.exp(1j * angle)
    g = g1 / (1 + c)
    end = complex(ma.phi_partial(g1, 1.0))
    full = complex(ma.phi(g1))
    w = g * c / 2
    E = mod.END_LEVEL   # Φ + E is what the filter multiplies (E = 0 for a pothole)
    sinh_form = (complex(mod.phi(g)) + E) * np.exp(w) * np.sinh(w) / w - E
    assert abs(end - full) <= 1e-13 * max(1.0, abs(full)) * (1 + 1 / abs(g))
    assert abs(full - sinh_form) <= 1e-13 * max(1.0, abs(full))
    assert ma.phi_partial(g1, 0.0) == 0


class _QuadAverage:
    """The same averaged road, built independently: r̄ by scipy.integrate.quad of the
    generated shape, its slope by the fundamental theorem; same η coordinate."""

    def __init__(self, mod, c):
        self.mod, self.c = mod, c
        self.END_LEVEL = float(mod.END_LEVEL)
        self.BREAKPOINTS = MovingAverage(mod, c).BREAKPOINTS

    def _ext(self, x):
        return 0.0 if x <= 0 else (self.END_LEVEL if x >= 1 else float(self.mod.shape(x)))

    def shape(self, eta):
        c = self.c
        out = []
        for e in np.atleast_1d(eta).ravel():
            xi = -c / 2 + e * (1 + c)
            a, b = xi - c / 2, xi + c / 2
            lo, hi = max(a, 0.0), min(b, 1.0)
            v = self.END_LEVEL * max(b - max(a, 1.0), 0.0)
            if hi > lo:
                v += quad(lambda u: float(self.mod.shape(u)), lo, hi, epsabs=1e-14,
                          epsrel=1e-13, limit=200,
                          points=[float(p) for p in self.mod.BREAKPOINTS if lo < p < hi] or None)[0]
            out.append(v / c)
        return np.reshape(out, np.shape(eta))

    def slope(self, eta):
        c = self.c
        out = [(1 + c) * (self._ext(-c / 2 + e * (1 + c) + c / 2)
                          - self._ext(-c / 2 + e * (1 + c) - c / 2)) / c
               for e in np.atleast_1d(eta).ravel()]
        return np.reshape(out, np.shape(eta))


@pytest.mark.slow
@pytest.mark.parametrize("name, L, b, v", [("cosine", 0.25, 0.3, 15.0),
                                           ("trapezoid", 0.1, 0.6, 10.0),
                                           ("half_sine", 0.4, 0.2, 20.0)])
def test_forces_with_a_footprint_against_time_integration(name, L, b, v):
    """The quarter-car and the half-car over a library pothole with a footprint, the whole
    event (t = 0 when the front edge of the first patch reaches the averaged road's start):
    ≤ 1e-8 of max|F| against DOP853 over the independently averaged road."""
    mod = daf(name)
    c = L / b
    ma = MovingAverage(mod, c)
    depth = 0.02
    for veh in (models.quarter_car(), models.half_car()):
        r = traverse(veh, Road([(0.0, ma, depth, b * (1 + c))]), v)
        sim = simulate(veh, _QuadAverage(mod, c), depth, b * (1 + c), v, t_after=0.5,
                       n_points=400)
        F = np.asarray(r.force(sim.event_t)).reshape(sim.event_t.size, -1)
        err = np.max(np.abs(F - sim.event_force)) / np.max(np.abs(sim.event_force))
        assert err <= 1e-8, (veh, err)


def test_footprint_lowers_the_peak_of_a_narrow_pothole():
    """Physics sanity (issue 10 item 4): on the quarter-car a 0.25 m footprint bridges a
    0.1 m cosine pothole at 20 m/s — the event peak drops by more than half."""
    qc = models.quarter_car()
    b, L, v = 0.1, 0.25, 20.0
    point = float(np.max(traverse(qc, Road([(L / 2, "cosine", 0.02, b)]), v).event_peak))
    ma = MovingAverage(daf("cosine"), L / b)
    avg = float(np.max(traverse(qc, Road([(0.0, ma, 0.02, b + L)]), v).event_peak))
    assert avg < 0.5 * point, (avg, point)


def test_bad_footprint_is_refused():
    for c in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="c = L/b must be a finite number > 0"):
            MovingAverage(daf("cosine"), c)
