"""Narrow Gaussians and a several-piece non-elementary shape through the special-function
routes (issue 13): σ = b/10 and b/20 dips, and a flat-bottomed pothole with Gaussian edges.

The modules are ``tests/data/narrow_generated/<name>.py``, written by ``dafgen generate
--shapes tests/data/narrow_shapes --out tests/data/narrow_generated`` (so every generator
gate passed); the slow test checks they are current. References, independent of the
generator: ``tests/data/narrow_refs.json`` (:mod:`narrow_stress`: mpmath quadrature /
steepest-descent rays at raised precision, :class:`reference.PartialReference`), and for the
one-piece dips also the exact erf form :class:`reference.GaussianReference` (mpmath,
adaptive precision). Bar: |error| ≤ 8·ε·max(1, κ_γ, κ_s)·|Φ| (κ_γ for Φ). Conventions: γ = λb/v
(dimensionless); s is the fraction of the shape crossed, the contact entering it at s = 0.
"""

import importlib.util
import math
import shutil
import subprocess

import numpy as np
import pytest
import sympy
from narrow_stress import DATA, GEN_DIR, SHAPE_DIR, SHAPES, load, pairs_for, reference_for
from partial_stress import bar_error, cached_rows, generate_check
from reference import GaussianReference
from stress import stress_points

from dafgen.codegen import special_pieces
from dafgen.codegen.safe_expr import ShapeError
from dafgen.codegen.symbols import xi
from dafgen.codegen.validate import validate

EPS = 2.220446049250313e-16
BAR = 8.0
REFS = load()
SIGMA = {"gaussian_b10": "0.1", "gaussian_b20": "0.05"}


def _module(name):
    spec = importlib.util.spec_from_file_location(f"narrow_{name}", GEN_DIR / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _rows(name):
    return cached_rows(REFS, name, "narrow_stress.py")


def _err(got, ref, kappa):
    return bar_error(got, ref, kappa, EPS)


@pytest.mark.parametrize("name", SHAPES)
def test_cache_matches_stress_set(name):
    g, s, *_ = _rows(name)
    pairs = pairs_for(name)
    assert len(pairs) == g.size
    assert np.array_equal(g, [p[0] for p in pairs]) and np.array_equal(s, [p[1] for p in pairs])


@pytest.mark.parametrize("name", SHAPES)
def test_phi_partial_meets_the_bar(name):
    g, s, ref, kg, ks = _rows(name)
    mod = _module(name)
    got = mod.phi_partial(g, s)
    one = np.array([mod.phi_partial(complex(z), float(x)) for z, x in zip(g, s)])  # small path
    assert np.all(np.isfinite(got)) and np.all(np.isfinite(one))
    for values in (got, one):
        err = _err(values, ref, np.maximum(kg, ks))
        i = int(np.argmax(err))
        assert err[i] <= BAR, (f"{name}: {err[i]:.3g} x max(1, kappa) eps at gamma={g[i]!r}, "
                               f"s={s[i]!r}: got {values[i]!r}, reference {ref[i]!r}")
    # the stress set contains the hard places: tiny s, s next to 1, |gamma| = 1e4, the
    # imaginary axis with |gamma| >= 200 (where the Taylor panels alone lost 11x the bar)
    assert np.min(s[s > 0]) < 1e-9 and np.max(s[s < 1]) > 1 - 1e-9 and np.sum(s == 1) >= 10
    assert np.max(np.abs(g)) >= 1e4 * 0.999
    assert np.sum((g.real == 0) & (np.abs(g) >= 200) & (s < 1)) >= 3


@pytest.mark.parametrize("name", SHAPES)
def test_phi_meets_the_bar_at_s_one(name):
    g, s, ref, kg, _ = _rows(name)
    m = s == 1.0
    got = _module(name).phi(g[m])
    err = _err(got, ref[m], kg[m])
    assert np.all(np.isfinite(got)) and err.max() <= BAR, (err.max(), g[m][np.argmax(err)])


@pytest.mark.parametrize("name", ["gaussian_b10", "gaussian_b20"])
def test_phi_of_the_dips_against_the_erf_form(name):
    """Φ on the library's Φ stress set (|γ| to 1e4 over the closed left half-plane, the
    imaginary axis to 1e150, the strip 0 ≤ Re γ ≤ 3, both sides of the series disk)."""
    mod = _module(name)
    radii = [(complex(b["center"]), b["radius"]) for b in mod.BRANCHES if b["kind"] == "series"]
    z = stress_points((), radii, seed=11, n=150)
    ref = GaussianReference(SIGMA[name])
    got = mod.phi(z)
    worst, where = 0.0, None
    for g, val in zip(z, got):
        want, kappa = ref.phi_and_kappa(g)
        e = 0.0 if want == 0 and val == 0 else abs(val - want) / abs(want) / (
            max(1.0, kappa) * EPS)
        if not e <= worst:
            worst, where = e, g
    assert math.isfinite(worst) and worst <= BAR, (worst, where)


@pytest.mark.parametrize("name", SHAPES)
def test_routes(name):
    mod = _module(name)
    outer = [b for b in mod.BRANCHES if b["kind"] == "special function"]
    assert len(outer) == 1 and "scaled erfc" in outer[0]["route"]
    assert ("several pieces" in outer[0]["route"]) == (name == "flat_gauss_edges")


def _valid(expr):
    return validate(expr, "<test>")


@pytest.mark.parametrize("expr", [
    sympy.Piecewise((sympy.sin(2 * sympy.pi * xi) ** 2, xi < sympy.Rational(1, 4)),
                    (1, xi < sympy.Rational(3, 4)),
                    ((sympy.exp(-50 * (xi - sympy.Rational(3, 4)) ** 2) - sympy.exp(
                        -sympy.Rational(25, 8))) / (1 - sympy.exp(-sympy.Rational(25, 8))),
                     True)),                                   # a sin piece: not this route
    sympy.Min(4 * xi, 1, 4 - 4 * xi),                          # polynomial pieces only
    (sympy.exp(-50 * (xi - sympy.Rational(1, 2)) ** 2) - sympy.exp(-sympy.Rational(25, 2))),
])
def test_several_piece_route_refuses_what_it_does_not_cover(expr):
    assert special_pieces.classify(_valid(expr)) is None


def test_several_piece_route_refuses_a_too_narrow_edge():
    q = sympy.Rational(1, 4)
    edge = (sympy.exp(-5000 * (xi - q) ** 2) - sympy.exp(-5000 * q**2)) / (1 - sympy.exp(
        -5000 * q**2))
    expr = sympy.Piecewise((edge, xi < q), (1, xi < 1 - q), (edge.subs(xi, 1 - xi), True))
    valid = _valid(expr)
    assert special_pieces.classify(valid) is not None
    with pytest.raises(ShapeError, match="too narrow a Gaussian"):
        special_pieces.plan(valid, "edges.py")


@pytest.mark.slow
def test_narrow_modules_are_current():
    """The committed modules are what ``dafgen generate`` writes from the shape files."""
    rc, out = generate_check(SHAPE_DIR, GEN_DIR)
    assert rc == 0, out


@pytest.mark.slow
@pytest.mark.parametrize("name", SHAPES)
def test_cached_references_recomputed(name):
    """A sample of the cache recomputed; for the one-piece dips the s = 1 rows also agree
    with the exact erf form (two independent references)."""
    g, s, ref, kg, ks = _rows(name)
    pr = reference_for(name)
    rng = np.random.default_rng(3)
    for i in rng.choice(g.size, size=5, replace=False):
        v, kg2, ks2 = pr(complex(g[i]), float(s[i]))
        assert abs(v - ref[i]) <= 4 * EPS * abs(v)
    if name in SIGMA:
        gr = GaussianReference(SIGMA[name])
        for i in np.flatnonzero(s == 1.0)[:12]:
            want, _ = gr.phi_and_kappa(complex(g[i]))
            assert abs(want - ref[i]) <= 1e-22 * abs(want), (g[i], want, ref[i])
    assert DATA.exists()


@pytest.mark.skipif(shutil.which("ruff") is None, reason="ruff is not installed")
def test_generated_narrow_modules_are_lint_clean():
    res = subprocess.run([shutil.which("ruff"), "check", "--config",
                          str(SHAPE_DIR.parents[2] / "pyproject.toml"), str(GEN_DIR)],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stdout
