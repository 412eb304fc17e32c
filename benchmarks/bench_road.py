"""Benchmark of measured profiles and roads (issue 10). Prints ratios measured in this run.

Half-car (dafgen.vehicle.models.half_car) over a 2000-sample profile (25 mm spacing, 50 m, random
walk heights, fixed seed):

1. Φ(γ) of the profile for ``--speeds`` speeds × 4 modes, against the yardstick of one
   complex ``np.exp`` per (γ, sample) (the least a direct sum would cost) and against one
   ``np.exp`` per γ;
2. Φ(γ, ξ_k) at every sample (``phi_nodes``) for the same γ;
3. the whole-event ``event_peak`` with the loads (``lift_off``) by ``dafgen.road.road.traverse``,
   which for a road of profiles runs the node march of ``dafgen.road.profile_event``, for
   ``--event-speeds`` speeds (default 1e4, the issue's target is ≤ 2 s), wall and CPU
   seconds; against the general engine (``engine="general"``, dafgen.vehicle.event.WholeEvent) on
   ``--general-speeds`` of those speeds in the same run (seconds per speed, the ratio, and
   the largest relative difference of event_peak, max_load, min_load); and against
   whole-event time integration of the same profile at one speed (``dafgen.simulate``,
   DOP853 rtol 1e-12, restarted at every sample);
4. the same with a 0.25 m footprint (moving average, piecewise quadratic);
   4b. the same profile resampled at unequal spacing (2000 samples, spacing 15–35 mm):
   every step length distinct, the march's slow path (``--event-speeds``/50 speeds);
5. a Road of 10 library features (cosine, half-sine, triangle, trapezoid, poly4 in turn,
   depths 1–3 cm, widths 0.3–1.2 m, 8 m apart) for ``--road-speeds`` speeds (default 1e4,
   the issue's target is ≤ 1 s), event_peak with the loads, wall and CPU seconds, by the
   road march (``dafgen.road.road_event.RoadEvent``, what ``traverse`` uses for a road of library
   features at many speeds); against the general engine (``engine="general"``) on
   ``--road-general-speeds`` (1000) of those speeds in the same run (seconds per speed, the
   ratio, the largest relative difference of event_peak, max_load, min_load); best of 3 runs
   after a warm-up, and again with ``--workers`` processes (best of 3); the load average is
   printed with each figure (the machine may be shared).

Run: ``python benchmarks/bench_road.py [--speeds N] [--event-speeds N] [--general-speeds N]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from dafgen import models  # noqa: E402
from dafgen.road.profile import Profile  # noqa: E402
from dafgen.road.road import Road, traverse  # noqa: E402
from dafgen.vehicle.simulation import simulate  # noqa: E402


def uneven(prof):
    """The profile resampled at unequal spacing (15–35 mm, fixed seed), 2000 samples."""
    rng = np.random.default_rng(7)
    x = np.cumsum(rng.uniform(0.015, 0.035, len(prof)))
    x = x - x[0]
    x = x * (prof.width / x[-1])
    return Profile.from_samples(x, prof.height(x) - prof.z[0])


def best_of(fn, repeat=3):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", type=int, default=10_000)
    ap.add_argument("--event-speeds", type=int, default=10_000)
    ap.add_argument("--general-speeds", type=int, default=10)
    ap.add_argument("--road-speeds", type=int, default=10_000)
    ap.add_argument("--workers", type=int, default=2,
                    help="part 5: also search the road in this many processes (1: skip)")
    ap.add_argument("--road-general-speeds", type=int, default=1000,
                    help="part 5: speeds for the general engine (per-speed cost falls with "
                         "the batch size, so the comparison needs a large batch)")
    ap.add_argument("--parts", default="12345",
                    help="which parts to run (digits 1–5; 4 includes 4b)")
    args = ap.parse_args()
    hc = models.half_car()
    rng = np.random.default_rng(20261214)
    x = np.arange(2000) * 0.025
    z = np.cumsum(rng.normal(0.0, 2e-4, x.size))
    prof = Profile.from_samples(x, z - z[0])
    lam = hc.eigenvalues
    v = np.linspace(5.0, 35.0, args.speeds)
    g = lam[None, :] * prof.width / v[:, None]
    print(f"profile: {len(prof)} samples, {prof.width:g} m; half-car, {lam.size} modes; "
          f"{g.size} values of γ")

    if "1" in args.parts:
        part1(prof, g)
    if "2" in args.parts:
        n_nodes = min(g.shape[0], 400)
        t_nodes = best_of(lambda: prof.phi_nodes(g[:n_nodes]), repeat=2) * (g.shape[0]
                                                                           / n_nodes)
        print(f"2. phi_nodes (all {len(prof)} samples): {t_nodes:.3f} s for all γ "
              f"(measured on {n_nodes} speeds, extrapolated)")
    ve = np.linspace(5.0, 35.0, args.event_speeds)
    if "3" in args.parts or "4" in args.parts:
        part34(args, hc, prof, ve)
    if "5" in args.parts:
        part5(args, hc)


def part1(prof, g):
    t_phi = best_of(lambda: prof.phi(g))
    big = g.ravel()[:max(1, 4_000_000 // len(prof))]
    t_exp1 = best_of(lambda: np.exp(g))
    t_expN = best_of(lambda: np.exp(np.multiply.outer(big, prof.BREAKPOINTS))) * \
        (g.size / big.size)
    print(f"1. phi: {t_phi:.3f} s = {t_phi / t_expN:.3f} × one np.exp per (γ, sample) "
          f"({t_expN:.2f} s, extrapolated), {t_phi / t_exp1:.0f} × one np.exp per γ")


def part34(args, hc, prof, ve):
    t_sim = best_of(lambda: simulate(hc, prof, -1.0, prof.width, 15.0, t_after=1.0,
                                     t_event=np.linspace(0, prof.width / 15 + 1.5, 2001)),
                    repeat=1)
    runs = []
    if "3" in args.parts:
        runs.append(("3. event_peak", prof, None, ve))
    if "4" in args.parts:
        runs += [("4. with a 0.25 m footprint", prof, 0.25, ve),
                 ("4b. unequal spacing", uneven(prof), None, ve[::50])]
    for label, road, fp, speeds in runs:
        _ = traverse(hc, road, speeds[:20], footprint=fp).event_peak  # warm-up
        vs = speeds
        vgs = vs[np.linspace(0, vs.size - 1, min(args.general_speeds, vs.size)).astype(int)]
        c0, w0 = time.process_time(), time.perf_counter()
        fast = traverse(hc, road, vs, footprint=fp)
        ep, lo = fast.event_peak, fast.lift_off
        w1, c1 = time.perf_counter(), time.process_time()
        g0 = time.perf_counter()
        gen = traverse(hc, road, vgs, footprint=fp, engine="general")
        gp = gen.event_peak
        g1 = time.perf_counter()
        per_g = (g1 - g0) / vgs.size
        sel = np.searchsorted(vs, vgs)
        diff = max(float(np.max(np.abs(gp / ep[sel] - 1))),
                   float(np.max(np.abs(gen.max_load / fast.max_load[sel] - 1))),
                   float(np.max(np.abs(gen.min_load - fast.min_load[sel]))
                         / np.max(np.abs(gen.min_load))))
        assert np.array_equal(gen.lift_off, lo[sel])
        per_f = (w1 - w0) / vs.size
        print(f"{label} ({fast.engine} engine): {vs.size} speeds in {w1 - w0:.2f} s wall, "
              f"{c1 - c0:.2f} s CPU ({per_f * 1e3:.2f} ms per speed; target 2 s for 1e4); "
              f"general engine {per_g * 1e3:.1f} ms per speed ({vgs.size} speeds, same run): "
              f"{per_g / per_f:.0f} × faster, largest relative difference {diff:.1e}"
              + (f"; time integration {t_sim:.2f} s per speed: {t_sim / per_f:.0f} × faster"
                 if fp is None and label.startswith("3") else ""))


def part5(args, hc):
    names = ("cosine", "half_sine", "triangle", "trapezoid", "poly4")
    feats = [(4.0 + 8.0 * k, names[k % 5], 0.01 + 0.02 * k / 9, 0.3 + 0.1 * k)
             for k in range(10)]
    road = Road(feats)
    vr = np.linspace(5.0, 35.0, args.road_speeds)
    vgr = vr[np.linspace(0, vr.size - 1, min(args.road_general_speeds, vr.size)).astype(int)]
    _ = traverse(hc, road, vr[:20]).event_peak  # warm-up (imports, first allocations)
    runs = []  # best of 3 (the machine may be shared: the load average is printed)
    for _ in range(3):
        c0, w0 = time.process_time(), time.perf_counter()
        rd = traverse(hc, road, vr)
        ep_r, lo_r = rd.event_peak, rd.lift_off
        w1, c1 = time.perf_counter(), time.process_time()
        runs.append((w1 - w0, c1 - c0))
    wall_1 = min(r[0] for r in runs)
    cpu_1 = min(r[1] for r in runs)
    w0, w1, c0, c1 = 0.0, wall_1, 0.0, cpu_1
    g0 = time.perf_counter()
    gen = traverse(hc, road, vgr, engine="general")
    gp = gen.event_peak
    per_g = (time.perf_counter() - g0) / vgr.size
    sel = np.searchsorted(vr, vgr)
    diff = max(float(np.max(np.abs(gp / ep_r[sel] - 1))),
               float(np.max(np.abs(gen.max_load / rd.max_load[sel] - 1))),
               float(np.max(np.abs(gen.min_load - rd.min_load[sel]))
                     / np.max(np.abs(gen.min_load))))
    assert np.array_equal(gen.lift_off, lo_r[sel])
    per_r = (w1 - w0) / vr.size
    load = os.getloadavg()[0]
    print(f"5. road of 10 library features ({rd.engine} engine): {vr.size} speeds in "
          f"{w1 - w0:.2f} s wall, {c1 - c0:.2f} s CPU (best of 3; walls "
          f"{', '.join(f'{r[0]:.2f}' for r in runs)}; {per_r * 1e3:.3f} ms per speed; target "
          f"1 s for 1e4; load average {load:.2f}); general engine {per_g * 1e3:.2f} ms per "
          f"speed ({vgr.size} speeds, same run): {per_g / per_r:.1f} × faster, largest "
          f"relative difference {diff:.1e}")
    if args.workers > 1:   # the same speeds searched in --workers forked processes
        walls = []
        for _ in range(3):
            w2 = time.perf_counter()
            rw = traverse(hc, road, vr, workers=args.workers)
            ep_w = rw.event_peak
            walls.append(time.perf_counter() - w2)
        print(f"   with workers={args.workers}: {min(walls):.2f} s wall (best of 3; "
              f"{', '.join(f'{x:.2f}' for x in walls)}), {(w1 - w0) / min(walls):.2f} × one "
              f"process; event peaks equal to "
              f"{np.max(np.abs(ep_w - ep_r)) / np.max(ep_r):.1e} (load average "
              f"{os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
