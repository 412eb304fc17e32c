"""``dafgen map``: force maps over a grid of pothole widths × speeds, drawn with matplotlib.

``--quantity``: event-peak, passage-peak, after-peak (peaks of |F| [N]), load-ratio
(max_load / static_load), or harmonics (the amplitude and peak after T_p [N] of every
harmonic and the peak of the summed force). ``--csv`` writes the grid in long form.

Sign convention: F is the paper's Eq. (2) dynamic contact force, positive when the tire
unloads. Units: SI (depth, width m; speed m/s; force N).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from dafgen.cli.runtime_options import (
    BadInput,
    add_vehicle_options,
    depth_arg,
    grid_arg,
    run_command,
)

__all__ = ["register", "map_forces", "map_event", "map_bytes", "QUANTITIES",
           "MAP_MEMORY_FRACTION"]

QUANTITIES = ("harmonics", "event-peak", "passage-peak", "after-peak", "load-ratio")


def register(subparsers):
    """Add the ``map`` subcommand to ``dafgen``'s subparsers."""
    m = subparsers.add_parser(
        "map", help="force maps over widths × speeds (PNG)",
        description="Over a grid of pothole widths [m] × speeds [m/s], per contact point: "
                    "--quantity harmonics (default) draws the amplitude [N] and peak after T_p "
                    "[N] of every mode and the peak of the summed force; event-peak, "
                    "passage-peak and after-peak draw that peak of |F| [N]; load-ratio draws "
                    "max_load/static_load. Cells where the tire lifts off (min load < 0) are "
                    "hatched.")
    add_vehicle_options(m, one_case=False)
    m.add_argument("--depth", type=depth_arg, default=0.01,
                   help="peak-to-peak depth a [m] (default 0.01; forces scale with it)")
    m.add_argument("--widths", type=grid_arg, required=True, metavar="A:B:N",
                   help="N widths from A to B [m]")
    m.add_argument("--speeds", type=grid_arg, required=True, metavar="A:B:N",
                   help="N speeds from A to B [m/s]")
    m.add_argument("--out", default="map.png",
                   help="output figure (default map.png); the extension picks the format "
                        "(png, pdf, svg, jpg, … whatever matplotlib can write); checked "
                        "before computing")
    m.add_argument("--csv", metavar="FILE", default=None,
                   help="also write the grid in long form (one row per speed × width × "
                        "contact [× mode]) to a CSV file")
    m.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes for the whole-event quantities (default: this process)")
    m.add_argument("--no-total", action="store_true",
                   help="skip the summed-force peak (the slow, numerical part)")
    m.add_argument("--quantity", default="harmonics", choices=QUANTITIES,
                   help="what to map (default harmonics: amplitude and peak per mode)")
    m.set_defaults(func=_map)


# ---------------------------------------------------------------------- map
_CHUNK_POINTS = 20000  # grid points per chunk (the summed-force peak is ~25 µs per point)


_OPEN_LINE = [False]  # a bar is drawn and its line not yet ended


def progress_line_open(reset=True):
    """True if a progress bar left stderr mid-line (so a message must start a new line).

    Parameters
    ----------
    reset : bool
        Forget the open line after asking (default True).

    Returns
    -------
    bool
    """
    is_open = _OPEN_LINE[0]
    if reset:
        _OPEN_LINE[0] = False
    return is_open


class _Progress:
    """A one-line text progress bar on stderr, shown only when there is more than one chunk."""

    WARN_SECONDS = 30.0
    """After the first chunk, a run estimated longer than this gets a one-line note."""

    def __init__(self, total, label, stream=None):
        import time

        self.total, self.label = total, label
        self.stream = sys.stderr if stream is None else stream
        self.enabled = total > 1
        self.done = 0
        self._clock = time.perf_counter
        self._t0 = self._clock()

    def step(self):
        self.done += 1
        if self.done == 1 and self.total > 1:
            est = (self._clock() - self._t0) * self.total
            if est > self.WARN_SECONDS:
                self.stream.write(f"note: {self.label} will take about {est:.0f} s "
                                  f"(measured on the first of {self.total} chunks)\n")
        if self.enabled:
            n = 30 * self.done // self.total
            self.stream.write(f"\r{self.label} [{'#' * n}{'.' * (30 - n)}] "
                              f"{self.done}/{self.total} chunks")
            _OPEN_LINE[0] = self.done != self.total
            if self.done == self.total:
                self.stream.write("\n")
            self.stream.flush()


def map_forces(vehicle, shape, depth, widths, speeds, total=True, progress=None):
    """Amplitude, peak (per harmonic) and summed-force peak over widths × speeds.

    Returns (amplitude, peak, total_peak) with shapes (S, W, m, p), (S, W, m, p), (S, W, m)
    [N] (or None for total_peak if ``total`` is False); S = len(speeds) [m/s],
    W = len(widths) [m]. The grid is processed in chunks of speed rows; ``progress`` (a
    callable with no argument) is called after each chunk.
    """
    W, S = len(widths), len(speeds)
    m, p = vehicle.n_contacts, vehicle.n_modes
    amp = np.empty((S, W, m, p))
    peak = np.empty((S, W, m, p))
    tot = np.empty((S, W, m)) if total else None
    rows = max(1, _CHUNK_POINTS // W)
    for s0 in range(0, S, rows):
        sl = slice(s0, min(S, s0 + rows))
        res = vehicle.pothole(shape, depth, widths[None, :], speeds[sl, None])
        amp[sl] = res.amplitude
        peak[sl] = res.peak
        if total:
            tot[sl] = res.total_peak
        if progress is not None:
            progress()
    return amp, peak, tot


def _map(args):
    try:
        _check_map_outputs(args)
        _check_map_memory(args)
    except BadInput as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return run_command(_map_body, args)


def _check_map_outputs(args):
    """--out/--csv: existing folder, a format matplotlib writes; before any computing."""
    import os

    from matplotlib.figure import Figure

    folder = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(folder):
        raise BadInput(f"--out {args.out}: the folder {folder} does not exist")
    ext = os.path.splitext(args.out)[1].lower().lstrip(".")
    formats = Figure().canvas.get_supported_filetypes()
    if ext not in formats:
        raise BadInput(f"--out {args.out}: "
                        + (f"unknown figure format {ext!r}" if ext else "no file extension")
                        + f"; use one of {', '.join('.' + f for f in sorted(formats))}")
    args.out_format = ext
    if args.csv is not None:
        folder = os.path.dirname(os.path.abspath(args.csv))
        if not os.path.isdir(folder):
            raise BadInput(f"--csv {args.csv}: the folder {folder} does not exist")


MAP_MEMORY_FRACTION = 0.5
"""A map may use at most this fraction of the memory available when it starts."""


def _available_memory():
    """Bytes of memory available now (Linux: MemAvailable), else 4 GiB."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 4 * 2**30


def map_bytes(n_points, m, p, quantity, csv=False):
    """Estimated peak memory [bytes] of a map of ``n_points`` grid points: the result arrays
    (float64), the figure's meshes (about 3 copies per panel) and, with --csv, the text."""
    per = (2 * m * p + m) if quantity == "harmonics" else 2 * m
    panels = (2 * p + 1) * m if quantity == "harmonics" else m
    b = n_points * 8 * (per + 3 * panels)
    if csv:
        b += n_points * m * (p + 1 if quantity == "harmonics" else 1) * 80
    return b


def _check_map_memory(args):
    from dafgen.vehicle.files import load_vehicle

    try:
        vehicle, _ = load_vehicle(args.vehicle)
    except ValueError:
        return  # reported by _setup
    W, S = len(args.widths), len(args.speeds)
    m, p = vehicle.n_contacts, vehicle.n_modes
    need = map_bytes(W * S, m, p, args.quantity, args.csv is not None)
    have = MAP_MEMORY_FRACTION * _available_memory()
    if need > have:
        per_point = need / (W * S)
        side = int(math.sqrt(have / per_point))
        raise BadInput(
            f"a {W} × {S} map needs about {need / 2**30:.3g} GiB, more than "
            f"{MAP_MEMORY_FRACTION:g} of the {have / MAP_MEMORY_FRACTION / 2**30:.3g} GiB "
            f"available; the largest grid that fits is about {side} × {side} "
            f"({side * side} points)")


_EVENT_CHUNK_POINTS = 2000  # grid points per chunk for the whole-event quantities


def _event_rows(W, workers):
    """Speed rows per chunk of a W-wide whole-event map: _EVENT_CHUNK_POINTS points in one
    process, workers × dafgen.vehicle.response.TASK_CASES with several (one task per process)."""
    chunk = _EVENT_CHUNK_POINTS
    if workers is not None and workers > 1:
        from dafgen.vehicle.response import TASK_CASES

        chunk = workers * TASK_CASES
    return max(1, chunk // W)


def map_event(vehicle, shape, depth, widths, speeds, quantity, progress=None, workers=None):
    """One whole-event quantity over widths × speeds (``workers``: processes for the
    search, in chunks of workers × dafgen.vehicle.response.TASK_CASES points).

    ``quantity``: "event-peak", "passage-peak", "after-peak" (|F| peaks [N]) or
    "load-ratio" (max_load / static_load). Returns (values (S, W, m), lift_off (S, W, m)
    bool, or None without a static load); S = len(speeds) [m/s], W = len(widths) [m].
    """
    if quantity not in QUANTITIES[1:]:
        raise ValueError(f"quantity must be one of {', '.join(QUANTITIES[1:])}; got "
                         f"{quantity!r}")
    if quantity == "load-ratio" and vehicle.static_load is None:
        raise ValueError("--quantity load-ratio needs the vehicle's static load: add "
                         "static_load = [N per contact] to the vehicle file")
    W, S = len(widths), len(speeds)
    m = vehicle.n_contacts
    vals = np.empty((S, W, m))
    lift = np.empty((S, W, m), dtype=bool) if vehicle.static_load is not None else None
    rows = _event_rows(W, workers)
    attr = {"event-peak": "event_peak", "passage-peak": "passage_peak",
            "after-peak": "total_peak", "load-ratio": "load_ratio"}[quantity]
    for s0 in range(0, S, rows):
        sl = slice(s0, min(S, s0 + rows))
        res = vehicle.pothole(shape, depth, widths[None, :], speeds[sl, None],
                              workers=workers)
        vals[sl] = getattr(res, attr)
        if lift is not None:
            lift[sl] = res.lift_off
        if progress is not None:
            progress()
    return vals, lift


def _map_body(args, vehicle, label, shape):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if args.quantity != "harmonics":
        return _map_event_body(args, vehicle, label, shape, plt)
    W, S = len(args.widths), len(args.speeds)
    total = not args.no_total
    chunks = math.ceil(S / max(1, _CHUNK_POINTS // W))
    bar = _Progress(chunks, f"map {W}×{S}")
    amp, peak, tot = map_forces(vehicle, shape, args.depth, args.widths, args.speeds,
                                total=total, progress=bar.step)
    m, p = vehicle.n_contacts, vehicle.n_modes
    cols = p + (1 if total else 0)
    fig, axes = plt.subplots(2 * m, cols, figsize=(3.6 * cols, 2.9 * 2 * m), squeeze=False,
                             sharex=True, sharey=True)
    freq = vehicle.frequency_hz
    for i in range(m):
        for j in range(p):
            for r, (data, what) in enumerate(((amp, "amplitude"), (peak, "peak after T_p"))):
                ax = axes[2 * i + r, j]
                _panel(fig, ax, args, data[:, :, i, j] / 1e3,
                       f"contact {i + 1}, mode {j + 1} ({freq[j]:.3g} Hz)\n{what} [kN]")
        if total:
            _panel(fig, axes[2 * i, p], args, tot[:, :, i] / 1e3,
                   f"contact {i + 1}, summed force\npeak after T_p [kN]")
            axes[2 * i + 1, p].axis("off")
            axes[2 * i, p].tick_params(labelbottom=True)
            axes[2 * i, p].set_xlabel("width b [m]")
    for ax in axes[-1]:
        ax.set_xlabel("width b [m]")
    for ax in axes[:, 0]:
        ax.set_ylabel("speed v [m/s]")
    fig.suptitle(f"{label}, {args.shape} pothole, depth {args.depth:g} m")
    fig.tight_layout()
    _save_figure(fig, args)
    plt.close(fig)
    if args.csv is not None:
        _map_csv_harmonics(args, amp, peak, tot)
    print(f"wrote {args.out}{_csv_note(args)}: {W} widths × {S} speeds, {m} contact(s) × "
          f"{p} mode(s); "
          f"largest amplitude {amp.max():.6g} N, largest peak {peak.max():.6g} N"
          + (f", largest summed peak {tot.max():.6g} N" if total else ""))
    return 0


def _map_event_body(args, vehicle, label, shape, plt):
    W, S = len(args.widths), len(args.speeds)
    workers = args.workers
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise BadInput(f"--workers must be an integer ≥ 1; got {workers}")
    chunks = math.ceil(S / _event_rows(W, workers))
    bar = _Progress(chunks, f"map {W}×{S}")
    vals, lift = map_event(vehicle, shape, args.depth, args.widths, args.speeds,
                           args.quantity, progress=bar.step, workers=workers)
    m = vehicle.n_contacts
    ratio = args.quantity == "load-ratio"
    fig, axes = plt.subplots(1, m, figsize=(4.6 * m, 3.8), squeeze=False)
    what = {"event-peak": "event peak |F| [kN]", "passage-peak": "passage peak |F| [kN]",
            "after-peak": "peak |F| after T_p [kN]",
            "load-ratio": "max load / static load"}[args.quantity]
    for i in range(m):
        ax = axes[0, i]
        _panel(fig, ax, args, vals[:, :, i] if ratio else vals[:, :, i] / 1e3,
               f"contact {i + 1}: {what}")
        if lift is not None and np.any(lift[:, :, i]):
            ax.contourf(args.widths, args.speeds, lift[:, :, i].astype(float),
                        levels=[0.5, 1.5], colors="none", hatches=["////"])
            ax.contour(args.widths, args.speeds, lift[:, :, i].astype(float), levels=[0.5],
                       colors="white", linewidths=0.8)
        ax.set_xlabel("width b [m]")
    axes[0, 0].set_ylabel("speed v [m/s]")
    note = "; hatched: lift-off (min load < 0)" if lift is not None and lift.any() else ""
    fig.suptitle(f"{label}, {args.shape} pothole, depth {args.depth:g} m{note}", fontsize=10)
    fig.tight_layout()
    _save_figure(fig, args)
    plt.close(fig)
    if args.csv is not None:
        _map_csv_event(args, vals, lift)
    n_lift = int(lift.any(axis=2).sum()) if lift is not None else 0
    unit = "" if ratio else " N"
    print(f"wrote {args.out}{_csv_note(args)}: {args.quantity}, {W} widths × {S} speeds, "
          f"{m} contact(s); "
          f"largest {vals.max():.6g}{unit}; lift-off in {n_lift} of {W * S} cells")
    return 0


def _save_figure(fig, args):
    """Write the figure whole (temp file in the same folder, then os.replace)."""
    import os
    import tempfile

    folder = os.path.dirname(os.path.abspath(args.out))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".map.", suffix=".tmp")
    os.close(fd)
    try:
        meta = {"Software": None} if args.out_format == "png" else None
        fig.savefig(tmp, dpi=100, format=args.out_format, metadata=meta)
        os.chmod(tmp, 0o644)
        os.replace(tmp, args.out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _csv_note(args):
    return "" if args.csv is None else f" and {args.csv}"


def _csv_header(args, what):
    return [f"# dafgen map --csv: vehicle {args.vehicle}, shape {args.shape}, depth "
            f"{args.depth:g} m (> 0 a depression); {what}",
            "# F = Eq. (2) dynamic contact force [N], positive when the tire unloads; peaks "
            "are of |F|; SI units (speed m/s, width m, forces N)"]


def _map_csv_harmonics(args, amp, peak, tot):
    from dafgen.outputs import atomic_write_text

    S, W, m, p = amp.shape
    rows = _csv_header(args, "per harmonic: amplitude and peak of |F| after T_p; mode "
                             "'sum': peak of the summed force after T_p")
    rows.append("speed_m_s,width_m,contact,mode,amplitude_n,peak_after_t_p_n")
    for a in range(S):
        for b in range(W):
            pre = f"{float(args.speeds[a])!r},{float(args.widths[b])!r}"
            for i in range(m):
                for j in range(p):
                    rows.append(f"{pre},{i + 1},{j + 1},{float(amp[a, b, i, j])!r},"
                                f"{float(peak[a, b, i, j])!r}")
                if tot is not None:
                    rows.append(f"{pre},{i + 1},sum,,{float(tot[a, b, i])!r}")
    atomic_write_text(args.csv, "\n".join(rows) + "\n")


def _map_csv_event(args, vals, lift):
    from dafgen.outputs import atomic_write_text

    S, W, m = vals.shape
    col = args.quantity.replace("-", "_") + ("" if args.quantity == "load-ratio" else "_n")
    rows = _csv_header(args, f"{args.quantity} over the whole event (t = 0 at the first "
                             "contact's entry); lift_off: min wheel load < 0 (empty without "
                             "a static load)")
    rows.append(f"speed_m_s,width_m,contact,{col},lift_off")
    for a in range(S):
        for b in range(W):
            for i in range(m):
                lo = "" if lift is None else str(bool(lift[a, b, i])).lower()
                rows.append(f"{float(args.speeds[a])!r},{float(args.widths[b])!r},{i + 1},"
                            f"{float(vals[a, b, i])!r},{lo}")
    atomic_write_text(args.csv, "\n".join(rows) + "\n")


def _panel(fig, ax, args, data, title):
    mesh = ax.pcolormesh(args.widths, args.speeds, data, shading="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax)
    ax.set_title(title, fontsize=9)

