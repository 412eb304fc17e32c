"""Stress set and cached mpmath references for the several-piece fallback shapes of issue 13
(``tests/data/piece_shapes``: a flat-bottomed pothole with circular-arc edges; generated
modules in ``tests/data/piece_generated``, made by ``dafgen generate --shapes
tests/data/piece_shapes --out tests/data/piece_generated``).

The (γ, s) pairs are :func:`partial_stress.stress_pairs` (|γ| log-uniform 1e-12…1e4 over the
closed left half-plane, the imaginary axis, s log-uniform from 1e-12, uniform, next to 1 and
to the breakpoints, and s = 1 exactly, where Φ(γ, 1) = Φ(γ)), plus points on both sides of
the seams of every piece's rules (|γ|·w at R_L = 45 and at the end-ray band edges 10 and 40,
w the piece width) with s = 1. The references are :class:`reference.PartialReference`
(mpmath tanh-sinh quadrature cut at the breakpoints and into sub-intervals of phase ≤ 3, or
steepest-descent rays at raised precision, the precision doubled until two evaluations
15 digits apart agree to 25; no code shared with the generator). The √ of each arc piece
keeps its cut off the swept region of the rays (its argument has a positive real part
wherever its imaginary part vanishes there). ``python tests/piece_stress.py [name ...]``
stores them in ``tests/data/piece_refs.json``.
"""

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
SHAPE_DIR = HERE / "data" / "piece_shapes"
GEN_DIR = HERE / "data" / "piece_generated"
DATA = HERE / "data" / "piece_refs.json"
SHAPES = ["arc_edges"]


def valid_shape(name):
    from dafgen.codegen.shape_file import read_shape
    from dafgen.codegen.validate import validate
    return validate(read_shape(str(SHAPE_DIR / f"{name}.py")).expr, name)


def pairs_for(name):
    from partial_stress import stress_pairs
    pieces = valid_shape(name).pieces
    bps = sorted({float(p.lo) for p in pieces} | {1.0})
    pairs = stress_pairs([], bps)
    rng = np.random.default_rng(31)
    for p in pieces:
        w = float(p.hi - p.lo)
        for edge in (10.0, 40.0, 45.0):
            for f in (1 - 1e-9, 1 + 1e-9):
                a = edge * f / w
                pairs += [(complex(v), 1.0) for v in
                          a * np.exp(1j * rng.uniform(np.pi / 2, np.pi, 2))]
    return pairs


def reference_for(name):
    from reference import PartialReference
    return PartialReference(valid_shape(name).pieces, smooth=False)


def main(names):
    from partial_stress import reference_rows, store_json
    for name in names:
        rows = reference_rows(reference_for(name), pairs_for(name))
        store_json(DATA, name, rows)
        print(name, len(rows), "references", flush=True)


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    main(sys.argv[1:] or SHAPES)
