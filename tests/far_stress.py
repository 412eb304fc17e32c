"""Stress set and cached mpmath references for Φ(γ, s) at large |γ| (issue 20).

Shapes: every one with a special-function or fallback route, the library's circular arc
(scaled Bessel I₁, algebraic ends) and Gaussian (scaled erfc), and the test shapes of
``tests/data/narrow_shapes`` (the narrow Gaussian σ = b/10 and the several-piece
Gaussian; not σ = b/20, whose reference did not converge within 1000 digits on the
steepest-descent rays at γ = −82.6 − 208i, s = 1: e^{−(ξ−½)²/(2σ²)} grows like e^{y²/(2σ²)}
a distance y off the real axis, and the two ray terms cancel) and
``tests/data/piece_shapes`` (flat bottom with circular-arc edges).

Pairs per shape (seeded):

* left half-plane: |γ| log-uniform 1e2…1.5e9 (the arc's stated limit), the argument
  uniform on [π/2, 3π/2], plus the negative real axis and the imaginary axis; each γ with
  two s drawn from: uniform on [0, 1], 1 − 10^{−u} (u uniform 1…12), log-uniform 1e-6…1,
  s = 1 exactly;
* right half-plane: |γ| log-uniform 1e2…1.5e9, the argument uniform on (−1.4, 1.4), plus
  real γ; s = u/Re γ for u in (300, 650, 700, 705, 720, 2000) (capped at 1) and s = 1:
  below, through and beyond the float64 overflow of Φ ≈ e^{Re γ·s};
* the issue's reproducers (circular arc): γ = −12189.39 + 1821.97j, s = 0.8223, and
  γ = −1e5 + 1e5j with s on ``np.linspace(0, 1, 100)`` (every eighth point, and every other
  one of the 32 that were NaN, s >= 0.68).

References: :func:`reference.far_reference` (mpmath quadrature or steepest-descent rays at
raised precision, no code shared with the generator), stored as decimal strings (the
right half-plane values exceed the float64 range) in ``tests/data/far_refs.json`` by
``python tests/far_stress.py [name ...]`` (about 10 minutes on one core).
"""

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE / "data" / "far_refs.json"
GAMMA_MAX = 1.5e9
# name: (folder of the shape file, package of its generated module, smooth, cut step)
SHAPES = {
    "circular_arc": ("shapes", "generated", False, None),
    "gaussian": ("shapes", "generated", True, None),
    "gaussian_b10": ("tests/data/narrow_shapes", "narrow_generated", True, "narrow"),
    "flat_gauss_edges": ("tests/data/narrow_shapes", "narrow_generated", True, "narrow"),
    "arc_edges": ("tests/data/piece_shapes", "piece_generated", False, None),
}
U_RIGHT = (300.0, 650.0, 700.0, 705.0, 720.0, 2000.0)


def left_pairs(seed, n=14):
    rng = np.random.default_rng(seed)
    a = 10 ** rng.uniform(2, np.log10(GAMMA_MAX), n)
    g = list(a * np.exp(1j * rng.uniform(np.pi / 2, 1.5 * np.pi, n)))
    g += [-3e3, -2e6, -GAMMA_MAX, 5e3j, -7e5j, 1e9j, -1e9 + 1e9j]
    pairs = []
    for z in g:
        for kind in rng.choice(4, size=2, replace=False):
            if kind == 0:
                s = rng.uniform(0, 1)
            elif kind == 1:
                s = 1 - 10 ** rng.uniform(-12, -1)
            elif kind == 2:
                s = 10 ** rng.uniform(-6, 0)
            else:
                s = 1.0
            pairs.append((complex(z), float(s)))
    return pairs


def right_pairs(seed, n=8):
    rng = np.random.default_rng(seed + 1)
    a = 10 ** rng.uniform(2, np.log10(GAMMA_MAX), n)
    g = list(a * np.exp(1j * rng.uniform(-1.4, 1.4, n))) + [800.0, 4e4]
    pairs = []
    for z in g:
        for u in rng.choice(U_RIGHT, size=3, replace=False):
            pairs.append((complex(z), float(min(1.0, u / z.real))))
        pairs.append((complex(z), 1.0))
    return pairs


def issue_pairs():
    s = np.linspace(0, 1, 100)
    pick = sorted(set(range(0, 100, 8)) | set(range(67, 100, 2)))
    return [(complex(-12189.39, 1821.97), 0.8223)] + [
        (complex(-1e5, 1e5), float(s[i])) for i in pick if s[i] > 0]


def pairs_for(name):
    seed = sorted(SHAPES).index(name)
    pairs = left_pairs(seed) + right_pairs(seed)
    return pairs + issue_pairs() if name == "circular_arc" else pairs


def reference_for(name):
    from reference import PartialReference, far_reference

    from dafgen.codegen.shape_file import read_shape
    from dafgen.codegen.validate import validate
    folder, _, smooth, cut = SHAPES[name]
    path = HERE.parent / folder / f"{name}.py"
    valid = validate(read_shape(str(path)).expr, name)
    if cut == "narrow":
        from narrow_stress import _narrow_reference
        base = _narrow_reference()
    else:
        base = PartialReference
    return far_reference(base)(valid.pieces, smooth=smooth)


def module_for(name):
    """The generated module of ``name`` (the library's through :func:`dafgen.daf`, a test
    shape's loaded from its file in ``tests/data``)."""
    import importlib.util

    from dafgen import daf
    pkg = SHAPES[name][1]
    if pkg == "generated":
        return daf(name)
    spec = importlib.util.spec_from_file_location(f"far_{name}", HERE / "data" / pkg
                                                  / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _row(args):
    import mpmath
    name, z, s = args
    v, kg, ks = reference_for(name).exact(z, s)
    return [z.real, z.imag, s, mpmath.nstr(v.real, 25), mpmath.nstr(v.imag, 25), kg, ks]


def load():
    from partial_stress import load_json
    return load_json(DATA)


def main(names, workers=2):
    from multiprocessing import Pool

    from partial_stress import store_json
    for name in names:
        jobs = [(name, z, s) for z, s in pairs_for(name)]
        with Pool(workers) as pool:
            rows = pool.map(_row, jobs, chunksize=1)
        store_json(DATA, name, rows)
        print(name, len(rows), "references", flush=True)


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    main(sys.argv[1:] or list(SHAPES))
