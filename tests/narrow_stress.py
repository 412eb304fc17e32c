"""Stress set and cached mpmath references for the narrow and several-piece Gaussian shapes
of issue 13 (``tests/data/narrow_shapes``; generated modules in
``tests/data/narrow_generated``, made by ``dafgen generate --shapes tests/data/narrow_shapes
--out tests/data/narrow_generated``).

The (γ, s) pairs are :func:`partial_stress.stress_pairs` (|γ| log-uniform 1e-12…1e4 over
the closed left half-plane, the imaginary axis, s log-uniform from 1e-12, uniform, next to
1 and to the breakpoints, and s = 1 exactly, where Φ(γ, 1) = Φ(γ)). The references are
:class:`reference.PartialReference` (mpmath quadrature / steepest-descent rays at raised
precision; no code shared with the generator) whose direct quadrature first cuts the
segments at multiples of SUB: a fixed-degree rule on a whole narrow Gaussian is not accurate to 25
digits, and two precisions of the same rule agree on the same wrong value (measured
8e-13 relative for σ = b/20 with one 40-node panel). Computing them takes minutes:
``python tests/narrow_stress.py [name ...]`` stores them in ``tests/data/narrow_refs.json``.
"""

import sys
from fractions import Fraction
from pathlib import Path

HERE = Path(__file__).resolve().parent
SHAPE_DIR = HERE / "data" / "narrow_shapes"
GEN_DIR = HERE / "data" / "narrow_generated"
DATA = HERE / "data" / "narrow_refs.json"
SHAPES = ["gaussian_b10", "gaussian_b20", "flat_gauss_edges"]
SUB = Fraction(1, 32)          # widest sub-piece of the reference (σ = b/20: 0.6 σ)


def valid_shape(name):
    from dafgen.codegen.shape_file import read_shape
    from dafgen.codegen.validate import validate
    return validate(read_shape(str(SHAPE_DIR / f"{name}.py")).expr, name)


def pairs_for(name):
    from partial_stress import stress_pairs
    bps = sorted({float(p.lo) for p in valid_shape(name).pieces} | {1.0})
    return stress_pairs([], bps)


def _narrow_reference():
    from reference import PartialReference

    class NarrowReference(PartialReference):
        """PartialReference whose direct quadrature cuts every segment at multiples of SUB
        first (the steepest-descent rays need no cut: their cut points would cancel)."""

        def _segment_direct(self, f, g, s, a, b):
            import mpmath
            step = mpmath.mpf(SUB.numerator) / SUB.denominator
            total = mpmath.mpc(0)
            lo = a
            while lo < b:
                hi = min(b, (mpmath.floor(lo / step + mpmath.mpf(10) ** -30) + 1) * step)
                total += super()._segment_direct(f, g, s, lo, hi)
                lo = hi
            return total

    return NarrowReference


def reference_for(name):
    return _narrow_reference()(valid_shape(name).pieces)


def compute(name):
    from partial_stress import reference_rows
    return reference_rows(reference_for(name), pairs_for(name))


def load():
    from partial_stress import load_json
    return load_json(DATA)


def main(names):
    from partial_stress import store_json
    for name in names:
        rows = compute(name)
        store_json(DATA, name, rows)
        print(name, len(rows), "references", flush=True)


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    main(sys.argv[1:] or SHAPES)
