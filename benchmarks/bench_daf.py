"""DAF engine benchmark (issue 2, §8): accuracy, throughput ratios, derivation times.

Run from the repository root:  python benchmarks/bench_daf.py [--points 1000000] [--quick]

* accuracy: worst err / (max(1, κ) ε) per shape on a stress set (mpmath references, as
  in tests/), for the generated ``phi`` and for naive ``sympy.lambdify`` of the closed form;
* throughput over 1e6 points with |γ| log-uniform in [1e-3, 1e3] and angles over the
  closed left half-plane, as ratios measured in this same run: against one ``np.exp`` on
  the same array (goal ≤ 4×) and against naive lambdify (goal ≤ 2×);
* derivation time per shape, with the cache off (``--throughput``: only the throughput of
  every library shape's ``phi``, no derivation);
* the partial DAF ``phi_partial(gamma, s)`` (``--partial`` runs only this section): time on
  1e6 (γ, s) pairs, every γ distinct (|γ| as above, s uniform on [0, 1]), and on the
  broadcast layout the runtime uses (γ of shape (1000, 1, 4) against s of shape
  (1000, 250, 1)), as ratios to one np.exp over 1e6 complex values (goal ≤ 4×); and the
  worst err/(max(1, κ_γ, κ_s) ε) on the cached mpmath stress set of
  tests/data/phi_partial_refs.json (``python tests/partial_stress.py`` recomputes it);
  then µs per call on the engine's call shapes γ (N, 1, p) × s (N, K, 1), small to large.
  ``--against REV`` also times the generated modules of git revision REV (read with
  ``git show``, executed in this process) on the same calls: before/after ratios.
"""

import argparse
import math
import subprocess
import sys
import time
import types
from pathlib import Path

import numpy as np
import sympy

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from reference import GaussianReference, Reference  # noqa: E402
from stress import stress_points  # noqa: E402

from dafgen import daf  # noqa: E402
from dafgen.codegen.build import build  # noqa: E402
from dafgen.codegen.derive import closed_form  # noqa: E402
from dafgen.codegen.shape_file import discover, read_shape  # noqa: E402
from dafgen.codegen.symbols import gamma  # noqa: E402
from dafgen.codegen.validate import validate  # noqa: E402

EPS = 2.220446049250313e-16


def best_time(fn, arg, repeat=5):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(arg)
        best = min(best, time.perf_counter() - t0)
    return best


def worst_error(values, points, ref, finite_only=False):
    """Worst err/(max(1, κ)ε); with ``finite_only``, (worst over finite values, #non-finite)."""
    worst, bad = 0.0, 0
    for z, got in zip(points, values):
        r, kappa = ref.phi_and_kappa(z)
        if r == 0:
            err = 0.0 if got == 0 else math.inf
        else:
            err = abs(got - r) / abs(r) / (max(1.0, kappa) * EPS)
        if not np.isfinite(err):
            bad += 1
            err = math.inf
        if finite_only and err == math.inf:
            continue
        worst = max(worst, err)
    return (worst, bad) if finite_only else worst


class BesselArc:
    """Φ = π e^{γ/2} I₁(γ/2) for r̃ = 2√(ξ(1−ξ)), and κ, at raised precision."""

    def phi_and_kappa(self, z):
        import mpmath

        z = complex(z)
        if z == 0:
            return 0j, 1.0
        with mpmath.workdps(40 + int(abs(math.log10(abs(z))))):
            g = mpmath.mpc(z.real, z.imag)

            def f(q):
                return mpmath.pi * mpmath.exp(q / 2) * mpmath.besseli(1, q / 2)

            v = f(g)
            return complex(v), float(abs(g * mpmath.diff(f, g) / v))


def partial_section(g, t_exp):
    """phi_partial: throughput ratios and the worst error on the cached stress set."""
    from partial_stress import SHAPES, load

    refs = load()
    rng = np.random.default_rng(11)
    s = rng.uniform(0, 1, g.size)
    gb = g[:4000].reshape(1000, 1, 4)
    sb = rng.uniform(0, 1, (1000, 250, 1))
    print("\npartial DAF phi_partial(gamma, s): ratios to one np.exp over the same number of "
          "values; err = worst err/(max(1, kappa_g, kappa_s) eps) on the cached stress set")
    head = (f"{'shape':13s} {'pairs':>6s} {'err':>6s} {'ns/pair':>8s} {'x np.exp':>8s} "
            f"{'bcast ns':>8s} {'x np.exp':>8s}")
    print(head)
    print("-" * len(head))
    for name in SHAPES:
        mod = daf(name)
        t = best_time(lambda a, m=mod: m.phi_partial(a, s), g, repeat=2)
        tb = best_time(lambda a, m=mod: m.phi_partial(a, sb), gb, repeat=2)
        rows = np.array(refs.get(name, np.zeros((0, 7))))
        err = float("nan")
        if rows.size:
            z = rows[:, 0] + 1j * rows[:, 1]
            ref = rows[:, 3] + 1j * rows[:, 4]
            kap = np.maximum(1, np.maximum(rows[:, 5], rows[:, 6]))
            got = mod.phi_partial(z, rows[:, 2])
            with np.errstate(all="ignore"):
                e = np.where(ref == 0, np.where(got == 0, 0.0, np.inf),
                             np.abs(got - ref) / np.abs(ref) / (kap * EPS))
            err = float(np.max(e))
        per = t / g.size
        perb = tb / (sb.size * 4)     # per pair of the (1000, 250, 4) broadcast
        print(f"{name:13s} {len(rows):6d} {err:6.2f} {per * 1e9:8.1f} {t / t_exp:8.2f} "
              f"{perb * 1e9:8.1f} {perb * g.size / t_exp:8.2f}")
    engine_calls(g, t_exp)


ENGINE_CALLS = [(1, 10, 4), (1, 1000, 4), (64, 8, 4), (64, 100, 4), (16, 1000, 6), (256, 8, 2)]


def module_at(rev, name):
    """The generated module ``name`` as committed at git revision ``rev`` (a baseline)."""
    code = subprocess.run(["git", "show", f"{rev}:generated/{name}.py"], cwd=ROOT, check=True,
                          capture_output=True, text=True).stdout
    mod = types.ModuleType(f"{name}_at_{rev}")
    exec(compile(code, f"<{rev}:generated/{name}.py>", "exec"), mod.__dict__)
    return mod


def against(rev, g):
    """phi_partial of this checkout against revision ``rev``, same calls, same process."""
    from partial_stress import SHAPES

    rng = np.random.default_rng(11)
    s = rng.uniform(0, 1, g.size)
    calls = [("1e6 distinct", g, s),
             ("bcast 1000x250x4", g[:4000].reshape(1000, 1, 4), rng.uniform(0, 1, (1000, 250, 1)))]
    for n, k, p in ENGINE_CALLS:
        calls.append((f"{n}x{k}x{p}", g[: n * p].reshape(n, 1, p), rng.uniform(0, 1, (n, k, 1))))
    calls.append(("scalar", complex(g[7]), float(s[7])))
    print(f"\nphi_partial: time at {rev} / time now (same calls, this process; > 1 = faster now)")
    head = f"{'shape':13s}" + "".join(f" {c[0]:>16s}" for c in calls)
    print(head)
    print("-" * len(head))
    for name in SHAPES:
        new, old = daf(name), module_at(rev, name)
        cells = []
        for _label, gg, ss in calls:
            rep = 2 if np.size(gg) * np.size(ss) > 1e5 else 20
            t_new = best_time(lambda a, m=new, ss=ss: m.phi_partial(a, ss), gg, repeat=rep)
            t_old = best_time(lambda a, m=old, ss=ss: m.phi_partial(a, ss), gg, repeat=rep)
            cells.append(f"{t_old / t_new:.2f}")
        print(f"{name:13s}" + "".join(f" {c:>16s}" for c in cells))


def engine_calls(g, t_exp):
    """Per-call time of phi_partial on the engine's layout, gamma (N, 1, p) x s (N, K, 1)."""
    rng = np.random.default_rng(5)
    per_exp = t_exp / g.size
    print("\nphi_partial per call on the engine layout gamma (N, 1, p) x s (N, K, 1) "
          "(gamma from the 1e6 set, s uniform): us per call, and x np.exp per value")
    head = f"{'shape':13s}" + "".join(f" {f'{n}x{k}x{p}':>16s}" for n, k, p in ENGINE_CALLS)
    print(head)
    print("-" * len(head))
    for name in ("cosine", "poly4", "gaussian", "circular_arc"):
        mod = daf(name)
        cells = []
        for n, k, p in ENGINE_CALLS:
            gg = g[: n * p].reshape(n, 1, p)
            ss = rng.uniform(0, 1, (n, k, 1))
            t = best_time(lambda a, m=mod, ss=ss: m.phi_partial(a, ss), gg, repeat=3)
            cells.append(f"{t * 1e6:8.0f} {t / (n * k * p) / per_exp:6.1f}x")
        print(f"{name:13s}" + "".join(f" {c:>16s}" for c in cells))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--stress", type=int, default=4000)
    ap.add_argument("--quick", action="store_true", help="fewer accuracy points")
    ap.add_argument("--partial", action="store_true", help="only the phi_partial section")
    ap.add_argument("--throughput", action="store_true",
                    help="only phi's throughput: every library shape, x np.exp, best of 5 "
                         "(no derivation, no accuracy section)")
    ap.add_argument("--against", metavar="REV", help="phi_partial before/after: also time the "
                    "generated modules of git revision REV on the same calls")
    args = ap.parse_args()
    n_stress = 600 if args.quick else args.stress

    rng = np.random.default_rng(2026)
    mag = 10 ** rng.uniform(-3, 3, args.points)
    ang = rng.uniform(np.pi / 2, 3 * np.pi / 2, args.points)
    g = mag * np.exp(1j * ang)

    t_exp = best_time(np.exp, g)
    print(f"baseline: one np.exp over {args.points:.0e} points: {t_exp * 1e9 / args.points:.1f} "
          "ns/point\n")
    if args.throughput:
        print(f"{'shape':13s} {'ns/pt':>7s} {'x np.exp':>8s}")
        for path in discover(ROOT / "shapes"):
            mod = daf(path.stem)
            t = best_time(mod.phi, g)
            t_exp = min(t_exp, best_time(np.exp, g))     # the baseline, re-measured beside it
            print(f"{path.stem:13s} {t * 1e9 / args.points:7.1f} {t / t_exp:8.2f}")
        return
    if args.partial:
        partial_section(g, t_exp)
        if args.against:
            against(args.against, g)
        return
    header = (f"{'shape':13s} {'derive s':>8s} {'ours err':>9s} {'naive err':>14s} "
              f"{'ns/pt':>7s} {'x np.exp':>8s} {'x naive':>8s}")
    print("accuracy: worst err/(max(1,kappa) eps) (naive: worst finite error + number of NaN/inf "
          "results); throughput as ratios in this run")
    print(header)
    print("-" * len(header))
    for path in discover(ROOT / "shapes"):
        src = read_shape(path)
        built = build(src, f"shapes/{path.name}", log=lambda m: None)
        mod = daf(src.name)
        t_ours = best_time(mod.phi, g)
        valid = validate(src.expr, str(path))
        try:
            cf = closed_form(valid.pieces)
        except Exception:
            cf = None
        if cf is None:
            # No closed form: the arc has an exact Bessel form (never used by dafgen).
            naive_err = naive_ratio = float("nan")
            naive_bad = 0
            ours_err = float("nan")
            if src.name == "circular_arc":
                radii = [(complex(b["center"]), b["radius"]) for b in mod.BRANCHES
                         if b["kind"] == "series"]
                z = stress_points((), radii, seed=7, n=n_stress)
                z = z[np.abs(z) < 1e12]
                ours_err = worst_error(mod.phi(z), z, BesselArc())
            elif src.name == "gaussian":
                radii = [(complex(b["center"]), b["radius"]) for b in mod.BRANCHES
                         if b["kind"] == "series"]
                z = stress_points((), radii, seed=7, n=n_stress)
                ours_err = worst_error(mod.phi(z), z, GaussianReference("0.2"))
        else:
            removable = [complex(sympy.N(p)) for p in cf.removable]
            ref = Reference(cf.expr, removable, valid.pieces)
            radii = [(complex(b["center"]), b["radius"]) for b in mod.BRANCHES
                     if b["kind"] == "series"]
            z = stress_points(removable, radii, seed=7, n=n_stress)
            naive = sympy.lambdify(gamma, cf.expr, "numpy")
            with np.errstate(all="ignore"):
                naive_vals = naive(z)
                t_naive = best_time(naive, g)
            ours_err = worst_error(mod.phi(z), z, ref)
            naive_err, naive_bad = worst_error(naive_vals, z, ref, finite_only=True)
            naive_ratio = t_ours / t_naive
        naive_txt = f"{naive_err:.3g}" + (f"+{naive_bad}nan" if cf is not None and naive_bad
                                            else "")
        print(f"{src.name:13s} {built.seconds:8.2f} {ours_err:9.3g} {naive_txt:>14s} "
              f"{t_ours * 1e9 / args.points:7.1f} {t_ours / t_exp:8.2f} {naive_ratio:8.2f}")
    print("\n(circular_arc, gaussian: no elementary closed form, so no naive lambdify; their "
          "accuracy is measured against the exact Bessel and erf forms)")
    partial_section(g, t_exp)
    if args.against:
        against(args.against, g)


if __name__ == "__main__":
    main()
