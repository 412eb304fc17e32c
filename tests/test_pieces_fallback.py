"""Several-piece shapes with non-elementary pieces through the per-piece fallback (issue 13):
a flat-bottomed pothole with circular-arc edges (``tests/data/piece_shapes/arc_edges.py``).

The module is ``tests/data/piece_generated/arc_edges.py``, written by ``dafgen generate
--shapes tests/data/piece_shapes --out tests/data/piece_generated`` (so every generator gate
passed); the slow test checks it is current. References, independent of the generator:
``tests/data/piece_refs.json`` (:mod:`piece_stress`: mpmath quadrature / steepest-descent
rays at raised precision, :class:`reference.PartialReference`). Bar: |error| ≤
8·ε·max(1, κ_γ, κ_s)·|Φ| (κ_γ alone for Φ). Conventions: γ = λb/v (dimensionless); s is the
fraction of the shape crossed, the contact entering it at s = 0.
"""

import importlib.util

import mpmath
import numpy as np
import pytest
import sympy
from partial_stress import bar_error, cached_rows, generate_check, load_json
from piece_stress import DATA, GEN_DIR, SHAPE_DIR, pairs_for, valid_shape

from dafgen.codegen import pieces_fallback
from dafgen.codegen.build import build
from dafgen.codegen.safe_expr import ShapeError
from dafgen.codegen.shape_file import ShapeSource, read_shape
from dafgen.codegen.symbols import xi

EPS = 2.220446049250313e-16
BAR = 8.0
REFS = load_json(DATA)


def _module(name="arc_edges"):
    spec = importlib.util.spec_from_file_location(f"piece_{name}", GEN_DIR / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _rows(name="arc_edges"):
    return cached_rows(REFS, name, "piece_stress.py")


def _err(got, ref, kappa):
    return bar_error(got, ref, kappa, EPS)


def test_cache_matches_stress_set():
    g, s, *_ = _rows()
    pairs = pairs_for("arc_edges")
    assert len(pairs) == g.size
    assert np.array_equal(g, [p[0] for p in pairs]) and np.array_equal(s, [p[1] for p in pairs])


def test_route_is_the_several_piece_fallback():
    mod = _module()
    assert mod.CLOSED_FORM is None and "3 pieces" in mod.METHOD
    outer = [b for b in mod.BRANCHES if b["kind"] != "series"]
    assert outer[0]["kind"] == "several-piece fallback" and outer[0]["flat_pieces"] == 1
    assert mod.BREAKPOINTS == (0.0, 0.2, 0.8, 1.0) and mod.END_LEVEL == 0.0


def test_phi_meets_the_bar():
    g, s, ref, kg, _ = _rows()
    one = s == 1.0
    assert one.sum() >= 60
    mod = _module()
    for values in (mod.phi(g[one]), np.array([mod.phi(complex(z)) for z in g[one]])):
        err = _err(values, ref[one], kg[one])
        i = int(np.argmax(err))
        assert err[i] <= BAR, f"{err[i]:.3g} x max(1, kappa) eps at gamma={g[one][i]!r}"
    # the set reaches |gamma| = 1e4, the imaginary axis, and both sides of every seam
    assert np.max(np.abs(g[one])) > 5e3 and np.any(g[one].real == 0)


def test_phi_partial_meets_the_bar():
    g, s, ref, kg, ks = _rows()
    mod = _module()
    got = mod.phi_partial(g, s)
    assert np.all(np.isfinite(got))
    err = _err(got, ref, np.maximum(kg, ks))
    i = int(np.argmax(err))
    assert err[i] <= BAR, (f"{err[i]:.3g} x max(1, kappa) eps at gamma={g[i]!r}, s={s[i]!r}: "
                           f"got {got[i]!r}, reference {ref[i]!r}")
    assert np.min(s[s > 0]) < 1e-9 and np.max(s[s < 1]) > 1 - 1e-9


def test_shape_and_slope_follow_the_arcs():
    mod = _module()
    x = np.array([0.0, 0.1, 0.2, 0.5, 0.8, 0.9, 1.0])
    want = np.array([0.0, 5 * np.sqrt(0.03), 1.0, 1.0, 1.0, 5 * np.sqrt(0.03), 0.0])
    assert np.max(np.abs(mod.shape(x) - want)) <= 4e-16
    # the edges meet the flat bottom tangentially: slope 0 at 0.2 and 0.8
    assert abs(mod.slope(0.2)) <= 1e-15 and abs(mod.slope(0.8)) <= 1e-15
    # next to the ends the edges are quarter ellipses: r = 5 sqrt(t (0.4 - t)), t = 1 - xi
    x = 1 - np.array([1e-12, 1e-9, 1e-6])
    t = 1 - x                      # exact (Sterbenz): the distance of the double x from 1
    assert np.max(np.abs(mod.shape(x) / (5 * np.sqrt(t * (0.4 - t))) - 1)) <= 1e-15


def test_large_real_part_is_finite_where_representable_and_never_nan():
    """Re γ > 700 (logarithms per term): against 40-digit quadrature where Φ is
    representable; ±inf per component, never NaN, beyond; real for real γ."""
    mod = _module()
    pieces = valid_shape("arc_edges").pieces
    with mpmath.workdps(40):
        for g in (650 + 3j, 705 + 0j, 705 + 50j):
            gm = mpmath.mpc(g)
            ref = gm * mpmath.fsum(
                mpmath.quad(lambda t, f=f, gm=gm: mpmath.exp(gm * (1 - t)) * f(t),
                            [float(p.lo), float(p.hi)])
                for f, p in ((sympy.lambdify(xi, p.expr, "mpmath"), p) for p in pieces))
            got = mod.phi(np.array([g]))[0]
            assert abs(got - complex(ref)) <= 1e-13 * abs(complex(ref)), (g, got, ref)
    big = mod.phi(np.array([720 + 3j, 800 + 1000j, 1e5 + 1j, 1e5 + 0j, 900 - 2j]))
    assert not np.any(np.isnan(big.real) | np.isnan(big.imag)), big
    assert np.all(np.isinf(big.real)) and big[3].imag == 0


def test_route_applies_only_to_several_pieces_without_gaussians():
    from narrow_stress import valid_shape as narrow_shape

    from dafgen.codegen.shape_file import read_shape
    from dafgen.codegen.validate import validate

    assert pieces_fallback.applies(valid_shape("arc_edges"))
    # Gaussian and polynomial pieces keep their own route; one piece is not several
    assert not pieces_fallback.applies(narrow_shape("flat_gauss_edges"))
    arc = validate(read_shape(str(SHAPE_DIR.parents[2] / "shapes" / "circular_arc.py")).expr,
                   "circular_arc")
    assert not pieces_fallback.applies(arc)


def test_a_piece_with_an_irrational_end_exponent_is_refused(tmp_path):
    """A piece whose r̃′ is not c·t^α with a rational α at an end (here ξ^√2 at 0: no
    Gauss–Jacobi/Laguerre weight for it) is refused: one clear error naming the file, the
    piece and the rule."""
    path = tmp_path / "odd_edge.py"
    path.write_text('"""A bump with an irrational power at its start, then flat."""\n\n'
                    'from sympy import Piecewise, Rational, sqrt\n\nfrom dafgen import xi\n\n'
                    'r = Piecewise((8 * xi**sqrt(2) * (Rational(1, 2) - xi), xi < Rational(1, 2)), '
                    '(0, True))\n')
    src = read_shape(path)
    assert isinstance(src, ShapeSource)
    with pytest.raises(ShapeError, match=r"odd_edge\.py.*piece 0.*end behaviour.*alpha > -1"):
        build(src, "shapes/odd_edge.py", log=lambda m: None)


@pytest.mark.slow
def test_generated_module_is_current():
    """The committed module is what ``dafgen generate`` writes from the shape file."""
    rc, out = generate_check(SHAPE_DIR, GEN_DIR)
    assert rc == 0, out
