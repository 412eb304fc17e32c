"""Benchmark of reading a long profile file (issue 20): time and peak memory of
``dafgen.Profile.read`` on a CSV of ``--samples`` samples (default 1e7, about 300 MB).

The file is written to a temporary folder (25 mm spacing, random-walk heights in metres,
the shortest repr of each double, header ``x_m,z_m``) and deleted afterwards. Each
measurement runs in a fresh subprocess, which prints its wall time and its peak resident
memory (``resource.getrusage(RUSAGE_SELF).ru_maxrss``, and VmHWM of /proc/self/status: on
Linux getrusage keeps the high-water mark the process had before exec, i.e. the parent's
size at the fork, so this script writes the files in chunks and stays small itself).
In the same subprocess, after the read, the baseline: ``numpy.loadtxt`` of the file's first
``--baseline`` lines (default 1e6) as a slice file; the ratio printed is

    (read seconds per sample) / (loadtxt seconds per sample),

measured in one process, so that the load of a shared machine cancels to first order.
The issue's targets: ≤ 30 s and ≤ 1 GB for 1e7 samples (before: 301 s and 5.5 GB).

Run: ``python benchmarks/bench_profile_read.py [--samples N] [--baseline N] [--erd]``
(``--erd`` also writes and reads the same samples as a one-channel ERD file in mm).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CHILD = r"""
import json, resource, sys, time, warnings
import numpy as np
path, base = sys.argv[1], sys.argv[2]
from dafgen.road.profile import Profile
t0 = time.perf_counter()
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    p = Profile.read(path)
t_read = time.perf_counter() - t0
rss_read = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
hwm = None
try:  # the peak of this process image alone (Linux; getrusage may include the parent's)
    with open("/proc/self/status") as fh:
        hwm = next(int(ln.split()[1]) for ln in fh if ln.startswith("VmHWM:"))
except (OSError, StopIteration, ValueError):
    pass
n = len(p)
del p
t0 = time.perf_counter()
b = np.loadtxt(base, delimiter=",", skiprows=1)
t_base = time.perf_counter() - t0
print(json.dumps(dict(n=n, t_read=t_read, rss_kb=rss_read, hwm_kb=hwm,
                      n_base=int(b.shape[0]), t_base=t_base)))
"""


def _chunks(n, seed=1, chunk=1_000_000):
    """(x [m], z [m]) in chunks: 25 mm spacing, a random walk (the same for both formats)."""
    rng = np.random.default_rng(seed)
    level = 0.0
    for k0 in range(0, n, chunk):
        k = np.arange(k0, min(n, k0 + chunk))
        z = level + np.cumsum(rng.normal(0.0, 2e-4, k.size))
        level = float(z[-1])
        yield k * 0.025, z


def write_csv(path, n):
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("x_m,z_m\n")
        for x, z in _chunks(n):
            fh.write("\n".join(f"{a!r},{b!r}" for a, b in zip(x.tolist(), z.tolist())))
            fh.write("\n")


def write_erd(path, n):
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(f"ERDFILEV2.00\n{1:7d},{n:7d},{-1:7d},{1:7d},{1:7d},{0.025!r:>14},{-1:7d},\n")
        fh.write("TITLE   bench\nUNITSNAMmm\nXUNITS  m\nEND\n")
        for _, z in _chunks(n):
            fh.write("\n".join(repr(v) for v in (z * 1e3).tolist()))
            fh.write("\n")


def measure(path, base):
    out = subprocess.run([sys.executable, "-c", CHILD, str(path), str(base)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def report(label, r, size):
    ratio = (r["t_read"] / r["n"]) / (r["t_base"] / r["n_base"])
    print(f"{label}: {r['n']:.3g} samples, {size / 1e6:.0f} MB: read {r['t_read']:.1f} s, "
          f"peak RSS {r['rss_kb'] / 1024:.0f} MB (getrusage; VmHWM "
          f"{(r['hwm_kb'] or 0) / 1024:.0f} MB); baseline np.loadtxt of {r['n_base']:.3g} "
          f"lines {r['t_base']:.2f} s; ratio per sample {ratio:.2f} "
          f"(load average {os.getloadavg()[0]:.1f})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=float, default=1e7)
    ap.add_argument("--baseline", type=float, default=1e6)
    ap.add_argument("--erd", action="store_true")
    args = ap.parse_args()
    n, nb = int(args.samples), int(min(args.baseline, args.samples))
    with tempfile.TemporaryDirectory() as tmp:
        csv = Path(tmp) / "long.csv"
        t0 = time.perf_counter()
        write_csv(csv, n)
        print(f"wrote {csv.stat().st_size / 1e6:.0f} MB in {time.perf_counter() - t0:.1f} s")
        base = Path(tmp) / "slice.csv"
        with open(csv, encoding="utf-8") as src, open(base, "w", encoding="utf-8") as dst:
            for _ in range(nb + 1):
                dst.write(src.readline())
        report("CSV", measure(csv, base), csv.stat().st_size)
        if args.erd:
            erd = Path(tmp) / "long.erd"
            write_erd(erd, n)
            report("ERD", measure(erd, base), erd.stat().st_size)


if __name__ == "__main__":
    main()
