"""Φ(γ, s) and Φ(γ) at large |γ| on both half-planes (issue 20): no NaN, one overflow rule.

Bar: |error| ≤ 8·ε·max(1, κ_γ, κ_s)·|Φ| (the bar of tests/test_phi_partial.py) against the
cached mpmath references of :mod:`far_stress` (quadrature or steepest-descent rays at
raised precision, independent of the generator), for every shape with a special-function
or fallback route, on the three call paths of ``phi_partial``: many pairs of distinct γ
(the carried prefix), one γ against many s (the prefix table of the runtime's layout) and
one pair per call (the small-call path in plain complex arithmetic). Where |Φ| exceeds the
float64 range (Re γ·s ≳ 709), the module docstring's overflow rule: ±inf in each component
with the signs of the true value's parts (0 for real γ), never NaN. Conventions: s is the
fraction of the shape crossed (time origin: the contact enters the irregularity at s = 0);
γ = λb/v is dimensionless.
"""

import mpmath
import numpy as np
import pytest
from far_stress import GAMMA_MAX, SHAPES, load, module_for, reference_for

from dafgen import daf

EPS = 2.220446049250313e-16
BAR = 8.0
MAXF = float(np.finfo(float).max)
REFS = load()
LIBRARY = ["circular_arc", "cosine", "gaussian", "half_sine", "poly2", "poly4", "ramp",
           "settlement", "sin4", "trapezoid", "triangle"]


def _rows(name):
    assert name in REFS, f"no cached references for {name}: run python tests/far_stress.py"
    rows = REFS[name]
    g = np.array([complex(r[0], r[1]) for r in rows])
    s = np.array([r[2] for r in rows])
    ref = [mpmath.mpc(mpmath.mpf(r[3]), mpmath.mpf(r[4])) for r in rows]
    kappa = np.array([max(1.0, r[5], r[6]) for r in rows])
    return g, s, ref, kappa


def _judge(g, s, got, ref, kappa):
    """(worst err / (max(1, κ) ε) over the representable references, [failures])."""
    worst, bad = 0.0, []
    for gi, si, v, r, k in zip(g, s, got, ref, kappa):
        where = f"gamma={gi!r}, s={si!r}: got {v!r}, reference {mpmath.nstr(r, 17)}"
        if np.isnan(v.real) or np.isnan(v.imag):
            bad.append("NaN at " + where)
            continue
        if abs(r) < MAXF / 2:
            rc = complex(r)
            err = abs(v - rc) / abs(rc) / (k * EPS) if rc != 0 else (0.0 if v == 0 else np.inf)
            worst = max(worst, err)
            if not err <= BAR:
                bad.append(f"err {err:.3g} at " + where)
        elif abs(r) > MAXF * (1 + 1e-9):     # beyond float64: +-inf per component
            for part, want in ((v.real, r.real), (v.imag, r.imag)):
                if want == 0:
                    ok = part == 0
                elif abs(want) < 1e-6 * abs(r):  # the sign hangs on the phase's rounding
                    ok = True
                else:
                    ok = np.isinf(part) and np.sign(part) == np.sign(float(want))
                if not ok:
                    bad.append("overflow rule broken at " + where)
    return worst, bad


@pytest.mark.parametrize("name", list(SHAPES))
def test_array_path(name):
    """All pairs in one call: distinct γ, each carried to its own panel."""
    g, s, ref, kappa = _rows(name)
    got = module_for(name).phi_partial(g, s)
    worst, bad = _judge(g, s, got, ref, kappa)
    assert not bad, f"{name}: {len(bad)} failures, first: {bad[0]}"
    assert worst <= BAR


@pytest.mark.parametrize("name", list(SHAPES))
def test_table_path(name):
    """One γ against many s (the runtime's (N, 1, p) x (N, K, 1) layout): the prefix
    table of each γ, more pairs than the small-call path takes."""
    g, s, ref, kappa = _rows(name)
    mod = module_for(name)
    got = np.empty(g.shape, dtype=complex)
    for z in np.unique(g):
        m = np.flatnonzero(g == z)
        reps = max(2, mod._SMALL // m.size + 1)
        vals = mod.phi_partial(np.array([z]), np.tile(s[m], reps))
        assert vals.shape == (m.size * reps,)
        got[m] = vals[:m.size]
    worst, bad = _judge(g, s, got, ref, kappa)
    assert not bad, f"{name}: {len(bad)} failures, first: {bad[0]}"


@pytest.mark.parametrize("name", list(SHAPES))
def test_one_pair_calls(name):
    """One pair per call (plain Python numbers): the small-call path where it applies."""
    g, s, ref, kappa = _rows(name)
    mod = module_for(name)
    got = np.array([complex(mod.phi_partial(complex(z), float(x))) for z, x in zip(g, s)])
    worst, bad = _judge(g, s, got, ref, kappa)
    assert not bad, f"{name}: {len(bad)} failures, first: {bad[0]}"


@pytest.mark.parametrize("name", list(SHAPES))
def test_phi_at_s_1(name):
    """phi on the references' s = 1 pairs, array and scalar: the same bar and overflow
    rule, and phi_partial(γ, 1) = phi(γ) exactly (inf included)."""
    g, s, ref, kappa = _rows(name)
    one = np.flatnonzero(s == 1.0)
    assert one.size >= 12
    mod = module_for(name)
    g1 = g[one]
    got = mod.phi(g1)
    worst, bad = _judge(g1, s[one], got, [ref[i] for i in one], kappa[one])
    assert not bad, f"{name}: {len(bad)} failures, first: {bad[0]}"
    scalar = np.array([complex(mod.phi(complex(z))) for z in g1])
    worst, bad = _judge(g1, s[one], scalar, [ref[i] for i in one], kappa[one])
    assert not bad, f"{name} (scalar phi): {len(bad)} failures, first: {bad[0]}"
    assert np.array_equal(mod.phi_partial(g1, 1.0), got)


def test_the_sets_cover_what_the_issue_asks():
    """|γ| from 1e2 to the arc's limit 1.5e9 on both half-planes, and overflowing pairs."""
    for name in SHAPES:
        g, s, ref, _ = _rows(name)
        left, right = g.real <= 0, g.real > 0
        assert np.min(np.abs(g[left])) < 1e3
        assert np.max(np.abs(g[left])) >= GAMMA_MAX * 0.999
        assert np.max(np.abs(g[right])) >= 1e7
        assert sum(abs(r) > MAXF for r in ref) >= 8
        assert sum(abs(r) < MAXF and x * z.real > 690 for r, x, z in zip(ref, s, g)) >= 3


def test_issue_reproducers():
    """The arc's NaN of issue 20: γ = −1e5 + 1e5j on np.linspace(0, 1, 100) (32 NaN for
    s ≳ 0.68) and the one-pair OverflowError at γ = −12189.39 + 1821.97j, s = 0.8223
    (cached references: in the arc's rows)."""
    mod = daf("circular_arc")
    s = np.linspace(0, 1, 100)
    v = mod.phi_partial(-1e5 + 1e5j, s)
    assert np.all(np.isfinite(v))
    g, gs, ref, kappa = _rows("circular_arc")
    m = np.flatnonzero(g == -1e5 + 1e5j)
    assert m.size >= 25
    k = np.searchsorted(s, gs[m])
    assert np.array_equal(s[k], gs[m])
    worst, bad = _judge(g[m], gs[m], v[k], [ref[i] for i in m], kappa[m])
    assert not bad and worst <= BAR
    one = mod.phi_partial(-12189.39 + 1821.97j, 0.8223)
    i = int(np.flatnonzero(g == -12189.39 + 1821.97j)[0])
    worst, bad = _judge(g[i:i + 1], gs[i:i + 1], np.array([one]), ref[i:i + 1], kappa[i:i + 1])
    assert not bad and worst <= BAR


@pytest.mark.parametrize("g", [-1.6e9 + 0j, 1.6e9j, -1e9 - 1.3e9j, 1.6e9 + 1j])
def test_arc_beyond_its_limit_raises(g):
    mod = daf("circular_arc")
    for s in (0.5, np.array([0.5] * 40), np.array([[0.3], [0.999]])):
        with pytest.raises(ValueError, match="verified for"):
            mod.phi_partial(g, s)


@pytest.mark.parametrize("name", LIBRARY + ["gaussian_b10", "flat_gauss_edges", "arc_edges"])
def test_right_half_plane_never_nan(name):
    """The issue's 3000 right-half-plane pairs (NaN at 1360 of them from Re γ ≈ 803): never
    NaN; ±inf only where Re γ·s is beyond the float64 range; Φ(γ, 1) = phi(γ); an
    infinite value has imaginary part 0 for real γ; phi itself never NaN there."""
    mod = module_for(name) if name in SHAPES else daf(name)
    rng = np.random.default_rng(20)
    n = 3000
    a = 10 ** rng.uniform(0, np.log10(GAMMA_MAX), n)
    g = a * np.exp(1j * rng.uniform(-np.pi / 2, np.pi / 2, n))
    g[::10] = g[::10].real
    s = rng.uniform(0, 1, n)
    s[::7] = 1.0
    v = mod.phi_partial(g, s)
    assert not np.any(np.isnan(v))
    inf = ~np.isfinite(v)
    assert inf.sum() > 300 and np.all(g[inf].real * s[inf] > 690)
    assert np.all(v[inf & (g.imag == 0)].imag == 0)
    p = mod.phi(g)
    assert not np.any(np.isnan(p))
    assert np.array_equal(v[s == 1.0], p[s == 1.0])
    few = [complex(mod.phi_partial(complex(z), float(x))) for z, x in zip(g[:200], s[:200])]
    assert not np.any(np.isnan(few))


def test_a_nan_inside_is_an_error_not_a_value(monkeypatch):
    """The guard: a NaN from inside (simulated) raises FloatingPointError naming the
    module, γ and s, on the array path, the small-call path and in phi."""
    mod = daf("circular_arc")

    def nan_block(g, xs, pre, out):
        out[:] = np.nan

    monkeypatch.setattr(mod, "_partial_block", nan_block)
    with pytest.raises(FloatingPointError, match=r"circular_arc.phi_partial.*gamma = .*s = "):
        mod.phi_partial(-3.0 + 1j, np.linspace(0.1, 0.9, 50))
    monkeypatch.setattr(mod, "_partial_1", lambda g, x, prefix: complex(np.nan, 0))
    with pytest.raises(FloatingPointError, match=r"gamma = \(-3\+1j\), s = 0\.5"):
        mod.phi_partial(-3.0 + 1j, 0.5)

    def nan_phi_block(flat, out):
        out[:] = np.nan

    monkeypatch.setattr(mod, "_phi_block", nan_phi_block)
    with pytest.raises(FloatingPointError, match=r"circular_arc.phi: NaN at gamma"):
        mod.phi(np.array([-5.0 + 2j, -1.0]))


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SHAPES))
def test_cached_references_recomputed(name):
    rows = REFS[name]
    ref = reference_for(name)
    rng = np.random.default_rng(11)
    for i in rng.choice(len(rows), size=4, replace=False):
        gr, gi, s, vr, vi, kg, ks = rows[i]
        v, kg2, ks2 = ref.exact(complex(gr, gi), s)
        with mpmath.workdps(40):   # the cached strings have 25 digits: read them at 40
            want = mpmath.mpc(mpmath.mpf(vr), mpmath.mpf(vi))
            assert abs(v - want) <= 1e-20 * abs(v)
        assert abs(max(kg2, ks2, 1) / max(kg, ks, 1) - 1) < 1e-3
