"""Issue 13 benchmark: the library gaussian before/after the special-function route.

Run from the repository root:  python benchmarks/bench_special.py [--points 1000000]
[--before REV] [--stress 600]

* "before" is ``generated/gaussian.py`` at git revision REV (default ``main``: the
  end-expansion fallback), "after" the working tree's (the scaled-erfc closed form);
* throughput on the DAF benchmark's distribution (bench_daf.py: |γ| log-uniform in
  [1e-3, 1e3], angles over the closed left half-plane), as ratios to one ``np.exp`` on
  the same array measured in this same run (goal ≤ 4×), best of 5, alternated;
* the same ratios per |γ| decade (200 000 points each, |γ| log-uniform in the decade,
  angles over the closed left half-plane): where the cost is;
* the same ratios for the narrow and several-piece shapes of tests/data/narrow_generated
  (issue 13: σ = b/10, b/20 dips, flat-bottomed pothole with Gaussian edges);
* accuracy: worst err / (8·max(1, κ)·ε) (units of the bar; ≤ 1 passes) on the stress set
  of tests/stress.py against the exact erf form of tests/reference.py (mpmath, adaptive
  precision, shares no code with the generator).
"""

import argparse
import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests"), str(ROOT / "benchmarks")]

from bench_daf import best_time  # noqa: E402
from reference import GaussianReference  # noqa: E402
from stress import stress_points  # noqa: E402

EPS = 2.220446049250313e-16
BAR = 8.0


def _load(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def worst_in_bars(mod, z, ref):
    worst = 0.0
    for g, got in zip(z, mod.phi(z)):
        want, kappa = ref.phi_and_kappa(g)
        err = 0.0 if want == 0 and got == 0 else abs(got - want) / abs(want) / (
            max(1.0, kappa) * EPS)
        worst = max(worst, err)
    return worst / BAR


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--before", default="main")
    ap.add_argument("--stress", type=int, default=600)
    args = ap.parse_args()
    old_src = subprocess.run(["git", "-C", str(ROOT), "show",
                              f"{args.before}:generated/gaussian.py"],
                             capture_output=True, text=True, check=True).stdout
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "gaussian_before.py"
        p.write_text(old_src)
        before = _load(p, "gaussian_before")
    after = _load(ROOT / "generated" / "gaussian.py", "gaussian_after")
    print(f"before: {args.before}:generated/gaussian.py  ({before.METHOD[:60]}...)")
    print(f"after:  generated/gaussian.py  ({after.METHOD[:60]}...)\n")

    rng = np.random.default_rng(2026)
    g = 10 ** rng.uniform(-3, 3, args.points) * np.exp(
        1j * rng.uniform(np.pi / 2, 3 * np.pi / 2, args.points))
    ratios = {"before": [], "after": []}
    for _ in range(3):              # alternate, so that a change of machine load hits both
        t_exp = best_time(np.exp, g)
        ratios["before"].append(best_time(before.phi, g) / t_exp)
        ratios["after"].append(best_time(after.phi, g) / t_exp)
    print(f"throughput, x one np.exp on {args.points:.0e} points (3 alternated rounds, "
          "best of 5 each):")
    for k, v in ratios.items():
        print(f"  {k:6s} " + "  ".join(f"{r:5.2f}" for r in v) + f"   (min {min(v):.2f})")
    print("  speed-up after/before per round: " + "  ".join(
        f"{b / a:4.2f}" for b, a in zip(ratios["before"], ratios["after"])))

    print("\nper |gamma| decade, x one np.exp on the same 200 000 points (3 alternated rounds, "
          "best of 5 each; min):")
    for lo in range(-3, 3):
        gd = 10 ** rng.uniform(lo, lo + 1, 200_000) * np.exp(
            1j * rng.uniform(np.pi / 2, 3 * np.pi / 2, 200_000))
        dec = {"before": [], "after": []}
        for _ in range(3):
            t_exp = best_time(np.exp, gd)
            dec["before"].append(best_time(before.phi, gd) / t_exp)
            dec["after"].append(best_time(after.phi, gd) / t_exp)
        b, a = min(dec["before"]), min(dec["after"])
        print(f"  1e{lo:+d} .. 1e{lo + 1:+d}: before {b:5.2f}  after {a:5.2f}  "
              f"speed-up {b / a:4.2f}")

    narrow = sorted((ROOT / "tests" / "data" / "narrow_generated").glob("[a-z]*.py"))
    if narrow:
        mods = []
        for path in narrow:
            rel = path.relative_to(ROOT).as_posix()
            old = subprocess.run(["git", "-C", str(ROOT), "show", f"{args.before}:{rel}"],
                                 capture_output=True, text=True)
            prev = None
            if old.returncode == 0:
                with tempfile.TemporaryDirectory() as tmp:
                    q = Path(tmp) / f"{path.stem}_before.py"
                    q.write_text(old.stdout)
                    prev = _load(q, f"narrow_{path.stem}_before")
            mods.append((path.stem, prev, _load(path, f"narrow_{path.stem}")))
        print("\nnarrow and several-piece shapes (tests/data/narrow_generated), x one np.exp "
              f"(3 rounds, best of 5 each; before = {args.before}):")
        rows = {(name, k): [] for name, _, _ in mods for k in ("before", "after")}
        for _ in range(3):
            t_exp = best_time(np.exp, g)
            for name, prev, mod in mods:
                if prev is not None:
                    rows[name, "before"].append(best_time(prev.phi, g) / t_exp)
                rows[name, "after"].append(best_time(mod.phi, g) / t_exp)
        for (name, k), v in rows.items():
            if v:
                print(f"  {name:18s} {k:6s} " + "  ".join(f"{r:5.2f}" for r in v)
                      + f"   (min {min(v):.2f})")
    print()

    ref = GaussianReference("0.2")
    for label, mod in (("before", before), ("after", after)):
        radii = [(complex(b["center"]), b["radius"]) for b in mod.BRANCHES
                 if b["kind"] == "series"]
        z = stress_points((), radii, seed=7, n=args.stress)
        print(f"accuracy {label:6s}: worst {worst_in_bars(mod, z, ref):.3f} x the bar "
              f"(8 max(1, kappa) eps) on {z.size} stress points")


if __name__ == "__main__":
    main()
