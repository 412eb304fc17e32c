"""Benchmark of the vehicle runtime (issue 3 §7). Prints ratios measured in this one run.

Half-car (dafgen.vehicle.models.half_car), cosine pothole, depth 2 cm, a 1000 × 1000 grid of widths
b ∈ [0.05, 3] m × speeds v ∈ [2, 40] m/s:

1. amplitudes and per-harmonic peaks of every contact force and mode by the DAF method
   (one vectorized call), best of a few repetitions;
2. the same quantity by direct time integration of Eq. (1) (dafgen.simulate, DOP853,
   rtol 1e-12) over the passage plus 1 s after it, on a random sample of grid points, the
   mean cost per point extrapolated to the whole grid;
3. the agreement of the two on that same sample: worst |F_DAF − F_sim| / max|F_sim|;
4. the whole event (issue 9): ``event_peak`` (with passage peak, after-T_p peak and loads,
   all from one search) on an ``--event-grid`` × ``--event-grid`` sub-grid of the same
   ranges, extrapolated to the full grid, in this process and with ``workers=--workers``
   processes (wall time), against whole-event time integration of the same
   sample (``dafgen.simulate`` with ``t_event``, DOP853 rtol 1e-12, passage + 1 s), and the
   agreement of ``force(t)`` with it; and the same sub-grid with ``phi_partial`` at every
   sample (the march of Φ switched off), as a baseline in the same process, and with the
   non-finite Φ guard (issue 20) switched off, the guard's own cost.

Also prints the grid time relative to one complex ``np.exp`` over the same number of
(point, mode) values, as a machine-independent yardstick.

Run: ``python benchmarks/bench_vehicle.py [--sample N] [--grid N] [--event-grid N]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

# run against this checkout (also when started as a script from anywhere)
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from dafgen import models  # noqa: E402
from dafgen.library import daf  # noqa: E402
from dafgen.vehicle.simulation import simulate  # noqa: E402


def _best(fn, repeat):
    best = np.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=1000, help="grid points per axis")
    ap.add_argument("--sample", type=int, default=20, help="time-integrated sample size")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2,
                    help="processes for the whole-event search in the workers= run (1: skip)")
    ap.add_argument("--event-grid", type=int, default=200,
                    help="points per axis of the whole-event sub-grid (1000 = the full grid)")
    args = ap.parse_args(argv)

    veh = models.half_car()
    shape = daf("cosine")
    depth = 0.02
    widths = np.linspace(0.05, 3.0, args.grid)[:, None]
    speeds = np.linspace(2.0, 40.0, args.grid)[None, :]
    n_pts = args.grid * args.grid

    def grid_run():
        r = veh.pothole(shape, depth, widths, speeds)
        return r, r.amplitude, r.peak

    grid_run()  # warm-up (page faults of the first large allocations)
    t_grid, (res, amp, peak) = _best(grid_run, args.repeat)
    t_build, _ = _best(lambda: veh.pothole(shape, depth, widths, speeds), args.repeat)

    z = np.exp(1j * np.linspace(0.0, 1.0, n_pts * veh.n_modes))
    t_exp, _ = _best(lambda: np.exp(z), args.repeat)

    rng = np.random.default_rng(0)
    ib = rng.integers(0, args.grid, args.sample)
    iv = rng.integers(0, args.grid, args.sample)
    t_sim = 0.0
    worst = 0.0
    t_sim_ev = 0.0
    worst_ev = 0.0
    for i, j in zip(ib, iv, strict=True):
        b, v = float(widths[i, 0]), float(speeds[0, j])
        t0 = time.perf_counter()
        sim = simulate(veh, shape, depth, b, v, t_after=1.0, n_points=401,
                       t_event=np.zeros(0))
        t_sim += time.perf_counter() - t0
        one = veh.pothole(shape, depth, b, v)
        F = one.contact_force(sim.t)
        worst = max(worst, np.max(np.abs(F - sim.force)) / np.max(np.abs(sim.force)))
        # the grid result at that point is the same as the scalar call
        assert np.allclose(res.complex_amplitude[i, j], one.complex_amplitude, rtol=1e-12)
        # the whole event: integration from the first entry to T_p + 1 s
        T_p = float(one.passage_time)
        t0 = time.perf_counter()
        sim_ev = simulate(veh, shape, depth, b, v, t_after=1.0, t_eval=np.zeros(1),
                          t_event=np.linspace(0.0, T_p + 1.0, 801))
        t_sim_ev += time.perf_counter() - t0
        Fe = one.force(sim_ev.event_t)
        worst_ev = max(worst_ev, np.max(np.abs(Fe - sim_ev.event_force))
                       / np.max(np.abs(sim_ev.event_force)))
    per_point = t_sim / args.sample
    t_sim_grid = per_point * n_pts

    print(f"half-car, cosine pothole, {args.grid} x {args.grid} = {n_pts:.0e} (width, speed) "
          f"points, {veh.n_contacts} contacts x {veh.n_modes} modes")
    print(f"DAF grid, amplitudes + peaks      : {t_grid:8.3f} s   (goal <= 1 s)")
    print(f"  of which complex amplitudes      : {t_build:8.3f} s")
    print(f"  ratio to one np.exp on {n_pts * veh.n_modes:.0e} values: {t_grid / t_exp:8.1f} x")
    print(f"time integration, per point        : {per_point * 1e3:8.2f} ms "
          f"(mean of {args.sample}, passage + 1 s)")
    print(f"time integration, whole grid (extr.): {t_sim_grid:8.0f} s")
    print(f"speed-up DAF vs time integration   : {t_sim_grid / t_grid:8.2e} x   (goal >= 1e5)")
    print(f"agreement on the sample            : worst |F_DAF - F_sim| / max|F_sim| = "
          f"{worst:.2e}")
    print(f"(amplitude max {np.max(amp):.4g} N, peak max {np.max(peak):.4g} N)")

    # ---------------------------------------------------------------- the whole event
    ne = args.event_grid
    ew = np.linspace(0.05, 3.0, ne)[:, None]
    es = np.linspace(2.0, 40.0, ne)[None, :]
    t0 = time.perf_counter()
    ev = veh.pothole(shape, depth, ew, es)
    ep = ev.event_peak
    t_event = time.perf_counter() - t0
    per_case = t_event / (ne * ne)
    t_event_full = per_case * n_pts
    t_exp1, _ = _best(lambda: np.exp(z[:ne * ne * veh.n_modes]), args.repeat)
    per_sim_ev = t_sim_ev / args.sample
    during = np.mean(ev.passage_peak > ev.total_peak)
    print(f"whole event ({ne} x {ne} sub-grid of the same ranges): event_peak + passage "
          f"peak + after peak + loads")
    print(f"  time on the sub-grid             : {t_event:8.3f} s = {t_event / t_exp1:.0f} x "
          f"np.exp over its {ne * ne * veh.n_modes:.0e} (point, mode) values")
    print(f"  per case                         : {per_case * 1e6:8.1f} us")
    print(f"  full {args.grid} x {args.grid} grid (extrapolated): {t_event_full:8.1f} s   "
          f"(goal <= 60 s)")
    print(f"  time integration of the event    : {per_sim_ev * 1e3:8.2f} ms per case "
          f"(mean of {args.sample}, passage + 1 s)")
    print(f"  speed-up per case                : {per_sim_ev / per_case:8.2e} x   (goal >= 1e3)")
    print(f"  agreement of force(t) on the sample: worst |F - F_sim| / max|F_sim| = "
          f"{worst_ev:.2e}")
    print(f"  passage peak > after-T_p peak in {during:.1%} of the (case, axle) values; "
          f"event peak max {np.max(ep):.4g} N")
    # the same sub-grid with the search in --workers processes (workers=, cases dealt out)
    if args.workers > 1:
        t0 = time.perf_counter()
        evw = veh.pothole(shape, depth, ew, es, workers=args.workers)
        epw = evw.event_peak
        t_w = time.perf_counter() - t0
        print(f"  with workers={args.workers} (processes)    : {t_w / (ne * ne) * 1e6:8.1f} us per "
              f"case wall, full grid (extrapolated) {t_w / (ne * ne) * n_pts:8.1f} s   "
              f"(goal <= 60 s); {t_event / t_w:.2f} x one process; results equal to "
              f"{np.max(np.abs(epw - ep)) / np.max(np.abs(ep)):.1e}")
    # the same sub-grid with Φ from phi_partial at every sample and refinement iterate (the
    # march of dafgen.vehicle.event switched off): the march's own gain, same process
    t0 = time.perf_counter()
    ev0 = veh.pothole(shape, depth, ew, es)
    for f in ev0._whole().features:
        f["march"] = False
    ep0 = ev0.event_peak
    t_off = time.perf_counter() - t0
    print(f"  with phi_partial at every sample : {t_off / (ne * ne) * 1e6:8.1f} us per case, "
          f"{t_off / t_event:.2f} x the marched search; results equal to "
          f"{np.max(np.abs(ep0 - ep) / np.max(np.abs(ep0))):.1e}")
    # the non-finite Φ guard (issue 20) switched off on the same sub-grid: its own cost
    t0 = time.perf_counter()
    ev1 = veh.pothole(shape, depth, ew, es)
    w1 = ev1._whole()
    w1._check_phi = lambda *a: None  # (this instance only)
    ep1 = ev1.event_peak
    t_noguard = time.perf_counter() - t0
    print(f"  without the non-finite Φ guard   : {t_noguard / (ne * ne) * 1e6:8.1f} us per case; "
          f"the guarded search takes {t_event / t_noguard:.3f} x that; results equal to "
          f"{np.max(np.abs(ep1 - ep) / np.max(np.abs(ep))):.1e}")


if __name__ == "__main__":
    main()
