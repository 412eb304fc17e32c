"""``dafgen verify``: the analytic force history of one case against direct time integration.

The independent reference is :func:`dafgen.simulate` (scipy's DOP853 on Eq. (1)). Exit
status 1 when max|F_analytic − F_simulated| over the event, relative to max|F_simulated|,
exceeds the tolerance. F is the paper's Eq. (2) dynamic contact force, positive when the
tire unloads; t = 0 at the first contact's entry. Units: SI (m, m/s, s, N).
"""

from __future__ import annotations

import sys

import numpy as np

from dafgen.cli.runtime_options import (
    add_vehicle_options,
    positive_arg,
    run_command,
    whole_event_error,
)

__all__ = ["register", "VERIFY_TOLERANCE"]

VERIFY_TOLERANCE = 1e-7
"""Largest accepted max|F_analytic − F_simulated| over the event, relative to max|F_simulated|."""


def register(subparsers):
    """Add the ``verify`` subcommand to ``dafgen``'s subparsers."""
    v = subparsers.add_parser(
        "verify", help="analytic forces vs direct time integration for one case",
        description="Integrates Eq. (1) with scipy (dafgen.simulate) and compares the force "
                    "history over the whole event (from the first entry, through every passage "
                    "and after T_p) with the analytic one, and the event peak with the "
                    "simulation's largest sample. Exit 1 if the disagreement, relative to "
                    "max|F|, exceeds the tolerance.")
    add_vehicle_options(v)
    v.add_argument("--t-after", type=positive_arg, default=None, metavar="S",
                   help="seconds simulated after T_p (default: until the slowest mode has "
                        "decayed by e^-4, at most 30 s)")
    v.add_argument("--tolerance", type=positive_arg, default=VERIFY_TOLERANCE,
                   help=f"largest accepted relative disagreement (default {VERIFY_TOLERANCE:g})")
    v.set_defaults(func=_verify)



# ---------------------------------------------------------------------- verify
def _verify(args):
    return run_command(_verify_body, args)


def _verify_body(args, vehicle, label, shape):
    from dafgen.vehicle.simulation import simulate

    if vehicle.matrices is None:
        print("error: --vehicle: verify needs a vehicle with matrices", file=sys.stderr)
        return 2
    slowest = float(np.min(-vehicle.eigenvalues.real))  # decay rate [1/s]; 0 if undamped
    t_after = args.t_after if args.t_after is not None else (
        min(30.0, 4.0 / slowest) if slowest > 0 else 30.0)
    res = vehicle.pothole(shape, args.depth, args.width, args.speed)
    T_p = float(res.passage_time)
    reason = whole_event_error(shape)
    if reason is not None:
        return _verify_after_only(args, vehicle, label, shape, res, t_after, reason)
    sim = simulate(vehicle, shape, args.depth, args.width, args.speed, t_after=t_after,
                   n_points=4001, t_event=np.linspace(0.0, T_p + t_after, 8001))
    analytic = res.force(sim.event_t)
    scale = float(np.max(np.abs(sim.event_force)))
    err = float(np.max(np.abs(analytic - sim.event_force)))
    rel = err / scale if scale > 0 else 0.0
    sampled = np.max(np.abs(sim.event_force), axis=0)
    # the analytic supremum can never be below a simulated sample (beyond the tolerance)
    peak_ok = bool(np.all(res.event_peak >= sampled - args.tolerance * scale))
    ok = rel <= args.tolerance and peak_ok
    print(f"vehicle  {label}; pothole {args.shape}, depth {args.depth:g} m, width "
          f"{args.width:g} m, speed {args.speed:g} m/s")
    print(f"time integration: solve_ivp DOP853, rtol 1e-12, {sim.event_t.size} samples over "
          f"the whole event, t = 0 (first entry) to T_p + {t_after:.4g} s (T_p = {T_p:.6g} s)")
    print("F = Eq. (2), positive when the tire unloads")
    for i in range(vehicle.n_contacts):
        print(f"contact {i + 1}: event peak {float(res.event_peak[i]):.6g} N (analytic "
              f"supremum); largest simulated sample {float(sampled[i]):.6g} N")
    if not peak_ok:
        print("event peak below a simulated sample: FAILED")
    print(f"force scale max|F| = {scale:.6g} N (largest |F| over the {sim.event_t.size} "
          "simulated samples, all contacts; `dafgen forces` prints the exact event peak, "
          f"the analytic supremum, which can be larger); max|analytic - simulated| = "
          f"{err:.3g} N")
    print(f"relative disagreement {rel:.3g} (tolerance {args.tolerance:g}): "
          + ("OK" if ok else "FAILED"))
    return 0 if ok else 1


def _verify_after_only(args, vehicle, label, shape, res, t_after, reason):
    """The after-T_p comparison, for a shape module without whole-event support."""
    from dafgen.vehicle.simulation import simulate

    sim = simulate(vehicle, shape, args.depth, args.width, args.speed, t_after=t_after,
                   n_points=4001)
    analytic = res.contact_force(sim.t)
    scale = float(np.max(np.abs(sim.force)))
    err = float(np.max(np.abs(analytic - sim.force)))
    rel = err / scale if scale > 0 else 0.0
    ok = rel <= args.tolerance
    print(f"vehicle  {label}; pothole {args.shape}, depth {args.depth:g} m, width "
          f"{args.width:g} m, speed {args.speed:g} m/s")
    print(f"whole event not verified: {reason}")
    print(f"time integration: solve_ivp DOP853, rtol 1e-12, {sim.t.size} samples over "
          f"{t_after:.4g} s after T_p = {sim.passage_time:.6g} s")
    print(f"force scale max|F| = {scale:.6g} N; max|analytic - simulated| = {err:.3g} N")
    print(f"relative disagreement {rel:.3g} (tolerance {args.tolerance:g}): "
          + ("OK" if ok else "FAILED"))
    return 0 if ok else 1
