"""The (γ, s) stress set for the partial DAF Φ(γ, s) and its cached mpmath references.

Stress set per shape (issue 9 §1): |γ| log-uniform 1e-12…1e4 over the closed left
half-plane, the imaginary axis, points 1e-14…1e-2 from every removable point (and at
them); each γ is paired with s drawn from: log-uniform 1e-12…1, uniform on [0, 1],
1 − 10^{−u} (u uniform 1…12), next to a breakpoint, and s = 1 exactly.

The references are :class:`reference.PartialReference` values (mpmath, independent of
the generator); computing them takes minutes, so they are stored in
``tests/data/phi_partial_refs.json`` by ``python tests/partial_stress.py [shape ...]``
and a slow test recomputes a sample of them.
"""

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE / "data" / "phi_partial_refs.json"
SHAPES = ["cosine", "half_sine", "poly2", "poly4", "sin4", "trapezoid", "triangle",
          "circular_arc", "gaussian", "ramp", "settlement"]


def stress_pairs(removable, breakpoints, seed=0, n=48):
    rng = np.random.default_rng(seed)
    a = 10 ** rng.uniform(-12, 4, n)
    g = list(a * np.exp(1j * rng.uniform(np.pi / 2, 1.5 * np.pi, n)))
    y = 10 ** rng.uniform(-12, 4, 12)
    g += list(1j * y) + list(-1j * y[:4]) + [-1e4, -1.0, 1e4j]
    for p in [0j, *removable]:
        d = 10 ** rng.uniform(-14, -2, 6)
        g += list(p + d * np.exp(1j * rng.uniform(0, 2 * np.pi, 6)))
        if p != 0:
            g.append(p)
    g = [complex(z) for z in g if z.real <= 0 or abs(z.real) < 1e-2]
    inner = [b for b in breakpoints if 0 < b < 1]
    pairs = []
    for k, z in enumerate(g):
        kinds = rng.choice(5, size=3, replace=False)
        for kind in kinds:
            if kind == 0:
                s = 10 ** rng.uniform(-12, 0)
            elif kind == 1:
                s = rng.uniform(0, 1)
            elif kind == 2:
                s = 1 - 10 ** rng.uniform(-12, -1)
            elif kind == 3 and inner:
                b = inner[k % len(inner)]
                s = b * (1 + rng.choice([-1, 1]) * 10 ** rng.uniform(-14, -2))
            else:
                s = 1.0
            pairs.append((z, float(min(max(s, 0.0), 1.0))))
    return pairs


def shape_pairs(name):
    """The stress pairs of a library shape: removable points as listed by its module,
    breakpoints from the validated shape file."""
    from dafgen import daf
    from dafgen.codegen.shape_file import read_shape
    from dafgen.codegen.validate import validate
    removable = [complex(v) for v in daf(name).REMOVABLE_POINTS]
    valid = validate(read_shape(str(HERE.parent / "shapes" / f"{name}.py")).expr, name)
    bps = sorted({float(p.lo) for p in valid.pieces} | {1.0})
    return stress_pairs(removable, bps)


def reference_for(name):
    from reference import PartialReference

    from dafgen.codegen.shape_file import read_shape
    from dafgen.codegen.validate import validate
    valid = validate(read_shape(str(HERE.parent / "shapes" / f"{name}.py")).expr, name)
    return PartialReference(valid.pieces, smooth=name != "circular_arc")


def reference_rows(ref, pairs):
    """[[Re γ, Im γ, s, Re Φ, Im Φ, κ_γ, κ_s], ...] of the reference ``ref`` at ``pairs``
    (the cache layout of every stress file: this one, narrow_stress, piece_stress)."""
    rows = []
    for z, s in pairs:
        v, kg, ks = ref(z, s)
        rows.append([z.real, z.imag, s, v.real, v.imag, kg, ks])
    return rows


def cached_rows(refs, name, script):
    """(γ, s, Φ, κ_γ, κ_s) arrays of ``name`` in a loaded cache ``refs``; a clear failure
    naming the ``script`` that fills it when the cache has none."""
    assert name in refs, f"no cached references for {name}: run python tests/{script}"
    rows = np.array(refs[name])
    return (rows[:, 0] + 1j * rows[:, 1], rows[:, 2], rows[:, 3] + 1j * rows[:, 4],
            rows[:, 5], rows[:, 6])


def bar_error(got, ref, kappa, eps=2.220446049250313e-16):
    """|got − ref| / (|ref|·max(1, κ)·ε) elementwise (0 where both are 0, inf where only
    ``ref`` is)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(ref == 0, np.where(got == 0, 0.0, np.inf),
                        np.abs(got - ref) / np.abs(ref) / (np.maximum(1.0, kappa) * eps))


def generate_check(shape_dir, gen_dir):
    """``dafgen generate --check`` of a folder of test shapes against its committed
    modules: (return code, output)."""
    import subprocess

    res = subprocess.run([sys.executable, "-m", "dafgen.cli", "generate", "--check",
                          "--shapes", str(shape_dir), "--out", str(gen_dir)],
                         capture_output=True, text=True)
    return res.returncode, res.stdout + res.stderr


def load_json(path):
    return json.loads(path.read_text()) if path.exists() else {}


def store_json(path, name, rows):
    """Put ``rows`` under ``name`` in the JSON cache at ``path`` (written whole: temp file,
    then rename)."""
    data = load_json(path)
    data[name] = rows
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=0, sort_keys=True))
    tmp.replace(path)


def compute(name):
    return reference_rows(reference_for(name), shape_pairs(name))


def load():
    return load_json(DATA)


def main(names):
    for name in names:
        rows = compute(name)
        store_json(DATA, name, rows)
        print(name, len(rows), "references", flush=True)


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    main(sys.argv[1:] or SHAPES)
