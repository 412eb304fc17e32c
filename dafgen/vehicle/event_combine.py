"""The whole-event extremes of a response: the engine's window [0, T_end] joined with the
after-T_end harmonics (:func:`combine_event`), optionally over forked processes
(:func:`_combine_event_parallel`), and the guards that refuse a search too large.

Results are dicts of (N, m) arrays over N flat cases and m contacts: ``max``/``min`` [N]
(signed F, positive when the tire unloads) with ``_t`` [s from t = 0, the first contact at
road position 0], ``_on`` (lowest contact on a feature, −1 none), ``_after`` (bool), and
``passage_max``/``passage_min`` with ``_t``.
"""

from __future__ import annotations

import numpy as np

from dafgen.vehicle.peaks import _signed_extremes_any

__all__ = ["combine_event", "MAX_EVENT_SAMPLES", "MIN_CASES_PER_WORKER", "TASK_CASES"]


MAX_EVENT_SAMPLES = 2e7
"""Largest number of samples the whole-event search may need for one case (the engine takes
8 per period of the fastest mode wherever a contact is on a feature, dafgen.vehicle.event): beyond
it (e.g. a 0.5 m pothole at 1e-5 m/s) the case is refused instead of exhausting memory."""


def _check_event_samples(w):
    """Refuse a whole event whose on-feature sampling would exceed MAX_EVENT_SAMPLES."""
    lam_max = float(np.max(np.abs(w.terms.lam)))
    ev = w.event_times()
    on_time = np.sum(np.diff(ev, axis=1), axis=1)  # upper bound of the on-feature time [s]
    need = on_time * 8 * lam_max / (2 * np.pi)
    k = int(np.argmax(need))
    if need[k] > MAX_EVENT_SAMPLES:
        raise ValueError(
            f"the whole event of case {k} lasts {on_time[k]:.3g} s: searching it needs about "
            f"{need[k]:.3g} samples (8 per period of the fastest mode, "
            f"{lam_max / (2 * np.pi):.3g} Hz), more than MAX_EVENT_SAMPLES = "
            f"{MAX_EVENT_SAMPLES:g}: the speed is too small for this "
            "width (raise the speed; the after-passage harmonics are still available)")


MIN_CASES_PER_WORKER = 2000
"""Fewest cases per process of the parallel whole-event search (``workers=``): below it
starting the processes costs more than it saves, and the search runs in this process."""


TASK_CASES = 25_000
"""Most cases per task of the parallel search (bounded memory per process)."""


def _check_workers(workers):
    """``workers``: None or 1 (this process), or an int ≥ 1 of processes for the whole-event
    search of many cases."""
    if workers is None:
        return 1
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ValueError(f"workers must be an integer ≥ 1 (processes for the whole-event "
                         f"search); got {workers!r}")
    return int(workers)


def _event_workers(workers, n_cases):
    import multiprocessing

    if workers <= 1 or n_cases is None or "fork" not in multiprocessing.get_all_start_methods():
        return 1   # (without fork the search stays in this process)
    return max(1, min(workers, n_cases // MIN_CASES_PER_WORKER))


_FORK_JOBS = {}
"""Results being searched in forked processes, by key: a forked process inherits them, so
nothing (shape modules, roads, vehicles) has to be pickled; only the results come back."""


def _fork_task(key, idx):
    return _FORK_JOBS[key]._event_subset(idx)


def _combine_event_parallel(res, workers):
    """combine_event over the cases of ``res`` (a PotholeResponse or RoadResponse) in
    ``workers`` forked processes: case k goes to task k mod T (T tasks of ≤ TASK_CASES
    cases: the cost of a case grows with b/v, so contiguous chunks of a width × speed grid
    would give one process most of the work), the tasks run as processes free up, and the
    results are joined back in case order. Every case is searched by the same code as in
    one process; the results agree to rounding (≤ 1e-13 relative: the search's internal
    blocks depend on the batch)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    n = int(np.prod(res.batch_shape))
    tasks = max(workers, -(-n // TASK_CASES))
    picks = [np.arange(k, n, tasks) for k in range(tasks)]
    key = id(res)
    _FORK_JOBS[key] = res
    # one task per worker: this process takes the first itself (one fork fewer, its caches
    # warm); more tasks than workers: all go to the pool, which balances them
    here = tasks == workers
    try:
        ctx = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(max_workers=workers - here, mp_context=ctx) as pool:
            futs = [pool.submit(_fork_task, key, i) for i in picks[here:]]
            first = [res._event_subset(picks[0])] if here else []
            parts = first + [f.result() for f in futs]   # in task order
    finally:
        _FORK_JOBS.pop(key, None)
    out = {}
    for name in parts[0]:
        first = parts[0][name]
        arr = np.empty((n,) + first.shape[1:], dtype=first.dtype)
        for i, part in zip(picks, parts):
            arr[i] = part[name]
        out[name] = arr
    return out


def combine_event(w):
    """The whole-event extremes of an engine: the window [0, T_end], then the harmonics after.

    The window's extremes come from ``w.extremes()``. After T_end, |F − offset| ≤ Σ|c|
    (Re λ ≤ 0, τ ≥ 0): rows where offset ± Σ|c| cannot beat the window's extreme keep it
    without a search; the others are searched with the window's extremes as floors (only a
    better value must be exact).

    Parameters
    ----------
    w : WholeEvent or ProfileEvent
        The engine (``extremes``, ``after_terms``, ``end_time``, ``terms``).

    Returns
    -------
    dict
        (N, m) arrays: ``max``/``min`` [N] with ``_t`` [s from t = 0], ``_on`` (lowest
        contact on a feature, −1 none), ``_after`` (bool); ``passage_max``/``passage_min``
        with ``_t``.
    """
    ext = w.extremes()  # (undamped modes: stretches between contacts are finite)
    c, off = w.after_terms()
    N, m, p = c.shape
    env = np.sum(np.abs(c), axis=-1)
    need = ((off + env) > ext["window_max"]) | ((off - env) < ext["window_min"])
    fmax, fmin = np.full(N * m, -np.inf), np.full(N * m, np.inf)
    tmax, tmin = np.zeros(N * m), np.zeros(N * m)
    rows = np.flatnonzero(need.ravel())
    if rows.size:
        found = _signed_extremes_any(
            c.reshape(-1, p)[rows], w.terms.lam, off.reshape(-1)[rows],
            floor_hi=ext["window_max"].reshape(-1)[rows],
            floor_lo=ext["window_min"].reshape(-1)[rows])
        fmax[rows], tmax[rows], fmin[rows], tmin[rows] = found
    t_end = w.end_time()[:, None]
    after = dict(max=fmax.reshape(N, m), max_t=tmax.reshape(N, m) + t_end,
                 min=fmin.reshape(N, m), min_t=tmin.reshape(N, m) + t_end)
    r = {}
    for name, better in (("max", np.greater), ("min", np.less)):
        win, win_t = ext["window_" + name], ext["window_" + name + "_t"]
        use_after = better(after[name], win)
        r[name] = np.where(use_after, after[name], win)
        r[name + "_t"] = np.where(use_after, after[name + "_t"], win_t)
        r[name + "_on"] = np.where(use_after, -1, ext["window_" + name + "_on"])
        r[name + "_after"] = use_after
        r["passage_" + name] = ext["passage_" + name]
        r["passage_" + name + "_t"] = ext["passage_" + name + "_t"]
    return r
