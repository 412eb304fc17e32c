"""Feasibility measurement (not a dafgen route): phi_partial by the exponential-polynomial
closed form, component by component, with a per-pair cancellation test.

Issue 9 §1 asks for phi_partial <= 4 np.exp per (γ, s) pair. One design (session 3 brief
H-A): write each elementary piece as r̃(ξ) = Σ_m P_m(ξ) e^{μ_m ξ}; then
Φ(γ, s) = γ Σ_m e^{μ_m s} Σ_n q_mn n! s^{n+1} φ_{n+1}((γ − μ_m) s), each component by its
closed form (γ/w)[e^{γs} P̂(0) − e^{μs} P̂(s)], w = γ − μ, P̂ = Σ_k P^(k)/w^k, or a Taylor
series of φ_k where |w s| < 1 (the removable points γ = μ, for every s). Each component is
accurate; their SUM is not where the components cancel, i.e. where r̃ is small against
Σ_m |P_m e^{μ_m ξ}| over the integration window (small s, s near 1, and for small |γ| every
s below ~0.35 for the cosine). This script evaluates that form on the benchmark's 1e6 pairs
(|γ| log-uniform in [1e-3, 1e3] over the closed left half-plane, s uniform on [0, 1]) for
the one-piece library shapes and prints, in one process:

* the cost of the closed-form pass alone, as a ratio to one np.exp over the same values;
* the fraction of pairs it may answer: Σ|component| (every term with its modulus, the
  natural scale of its rounding error) <= 2 |Φ| — the others would need the Taylor-panel
  route as well;
* for those pairs, the largest relative difference from the generated phi_partial in ε.

Run: python benchmarks/explore_ep_partial.py. Measured 2026-12-14 (loaded 2-core machine):
the pass costs 4-14 np.exp and answers 14-55 % of the pairs, so the design cannot reach
<= 4 np.exp with the Taylor route as the fallback for the rest; see the README (partial DAF,
Speed).
"""

import math
import sys
import time
from pathlib import Path

import numpy as np
import sympy

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT)]

from dafgen import daf  # noqa: E402
from dafgen.codegen.derive import _terms  # noqa: E402
from dafgen.codegen.shape_file import read_shape  # noqa: E402
from dafgen.codegen.validate import validate  # noqa: E402

INV = [1 / math.factorial(k) for k in range(40)]


def fast(g, s, comps, T=2.0, JT=18):
    """(Φ by components, answered) for 1-d g, s of a one-piece shape; ``comps`` lists
    (μ, [q_0, q_1, ...]) with r̃(ξ) = Σ_μ e^{μξ} Σ_n q_n ξ^n. ``answered``: the sum of the
    components' natural scales is <= T |Φ|."""
    E = np.exp(g * s)
    aE = np.abs(E)
    v = np.zeros(g.shape, complex)
    S = np.zeros(g.shape)
    for mu, q in comps:
        d = len(q) - 1
        w = g - mu
        z = w * s
        az = np.abs(z.real) + np.abs(z.imag)
        em = np.exp(mu * s) if mu != 0 else None
        small = az < 1.0
        # large: IBP (gamma/w)[E P^(0) - e^{mu t} P^(t)], P^(u) = sum_k P^(k)(u)/w^k
        u = 1.0 / w
        # P^(0) = sum_k k! q_k u^k ; P^(t): derivatives at t
        p0 = q[d] * math.factorial(d)
        for k in range(d - 1, -1, -1):
            p0 = p0 * u + q[k] * math.factorial(k)
        # P^(t) = sum_k u^k P^(k)(t)
        # derivatives of P at t via Horner table
        der = []
        coeffs = list(q)
        for _k in range(d + 1):
            val = coeffs[-1] * np.ones_like(s)
            for c in coeffs[-2::-1]:
                val = val * s + c
            der.append(val)
            coeffs = [c * (i + 1) for i, c in enumerate(coeffs[1:])] or [0.0]
        pt = der[d] * np.ones(g.shape, complex)
        for k in range(d - 1, -1, -1):
            pt = pt * u + der[k]
        et = em if em is not None else 1.0
        gw = g * u
        comp = gw * (E * p0 - et * pt)
        # natural scale: every term of the two sums taken with its modulus
        aw = 1.0 / np.abs(w)
        a0 = abs(q[d]) * math.factorial(d)
        for k in range(d - 1, -1, -1):
            a0 = a0 * aw + abs(q[k]) * math.factorial(k)
        absder = []
        coeffs = [abs(c) for c in q]
        for _k in range(d + 1):
            val = coeffs[-1] * np.ones_like(s)
            for c in coeffs[-2::-1]:
                val = val * s + c
            absder.append(val)
            coeffs = [c * (i + 1) for i, c in enumerate(coeffs[1:])] or [0.0]
        at = absder[d] * np.ones(g.shape)
        for k in range(d - 1, -1, -1):
            at = at * aw + absder[k]
        sc = np.abs(gw) * (aE * a0 + at)
        # small branch
        idx = np.flatnonzero(small)
        if idx.size:
            zs = z[idx]
            ts = s[idx]
            n = d + 1
            f = np.full(zs.shape, INV[n + JT - 1], complex)
            for j in range(JT - 2, -1, -1):
                f = f * zs + INV[n + j]
            acc = q[d] * math.factorial(d) * f
            for k in range(d, 0, -1):
                f = zs * f + INV[k]
                acc = acc * ts + q[k - 1] * math.factorial(k - 1) * f
            val = g[idx] * ts * acc
            if em is not None:
                val = val * em[idx]
            comp[idx] = val
            bound = sum(abs(c) * ts ** k / (k + 1) for k, c in enumerate(q))
            sc[idx] = np.abs(g[idx]) * ts * bound * (1 + 1.72 * az[idx])
        v += comp
        S += sc
    ok = S <= T * np.abs(v)
    return v, ok



def components(name):
    """(μ, [q_0, q_1, ...]) per exponential of the one-piece shape ``name``."""
    valid = validate(read_shape(ROOT / "shapes" / f"{name}.py").expr, name)
    assert len(valid.pieces) == 1
    comps = {}
    for c, k, b in _terms(valid.pieces[0].expr):
        comps.setdefault(complex(sympy.N(b)), {})[k] = complex(sympy.N(c))
    out = []
    for mu, dd in comps.items():
        q = [dd.get(k, 0) for k in range(max(dd) + 1)]
        out.append((mu, [x.real for x in q] if all(x.imag == 0 for x in q) else q))
    return out


def main():
    rng = np.random.default_rng(11)
    n = 1_000_000
    a = 10 ** rng.uniform(-3, 3, n)
    g = a * np.exp(1j * rng.uniform(np.pi / 2, 1.5 * np.pi, n))
    s = rng.uniform(0, 1, n)
    print(f"{'shape':10s} {'pass x np.exp':>13s} {'answered':>9s} {'max diff/eps':>12s}")
    for name in ("cosine", "half_sine", "sin4", "poly2", "poly4"):
        comps = components(name)
        ratios = []
        for _ in range(2):
            t0 = time.perf_counter()
            np.exp(g)
            t_exp = time.perf_counter() - t0
            t0 = time.perf_counter()
            for start in range(0, n, 65536):
                fast(g[start:start + 65536], s[start:start + 65536], comps)
            ratios.append((time.perf_counter() - t0) / t_exp)
        v, ok = fast(g[:200000], s[:200000], comps)
        ref = daf(name).phi_partial(g[:200000], s[:200000])
        with np.errstate(all="ignore"):
            diff = np.abs(v - ref) / np.abs(ref) / 2.220446049250313e-16
        print(f"{name:10s} {min(ratios):13.2f} {ok.mean():9.1%} {diff[ok].max():12.2f}")


if __name__ == "__main__":
    main()
