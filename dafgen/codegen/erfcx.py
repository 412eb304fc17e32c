"""The scaled complementary error function of the Gaussian route, as generated code.

e(t) = √π·erfcx(t) and f(t) = 1 − t·e(t) on Re t ≥ 0: Taylor cells of degree ``DEGREE``
and side ``CELL`` on [0, REACH]², coefficients at ``TABLE_DPS`` digits from mpmath and the
exact recurrence of erfcx, and the asymptotic series beyond, in bands of |t|. ``erfcx_code``
prints the table and ``_erfcx_f`` (numpy only) for :mod:`~dafgen.codegen.special` (one
Gaussian piece) and :mod:`~dafgen.codegen.special_pieces` (several pieces); the evaluator
is checked against mpmath by ``special._check_table`` before any module is written.
The literal printers ``_tuple``, ``_row`` and ``_real_row`` are shared with
:mod:`~dafgen.codegen.bessel`.
"""

import functools
import math
import textwrap

import mpmath
import numpy as np

from dafgen.codegen.printer import number

CELL = 0.5               # Taylor cells [i, i+1] x [j, j+1] * CELL, 0 <= i, j < NCELL
NCELL = 14               # so the cells cover [0, 7] x [0, 7] (conjugate symmetry for Im t < 0)
REACH = CELL * NCELL     # beyond (|t| >= REACH there): the asymptotic series
E_CELLS = 1.0            # cells inside [0, E_CELLS]^2 hold e itself, the others f
                         # (E_CELLS / CELL an integer)
DEGREE = 20              # Taylor degree per cell (radius sqrt(2)/4): <= 1 ulp, checked below
# beyond: the asymptotic series sqrt(pi) erfcx t = (1/t) sum_k (-1)^k (2k-1)!! w^k, w = 1/(2t^2)
# (|t| below, terms; measured <= 2.4 eps against mpmath on Re t >= 0, the imaginary axis
# included: the Stokes correction e^{-|t|^2} is below 1e-21 there)
ASYMPTOTIC_BANDS = ((8.0, 26), (12.0, 20), (20.0, 13), (50.0, 9), (math.inf, 6))
TABLE_DPS = 40
F_MAX = 1.0               # max |f(t)| over Re t >= 0 (checked in _check_table)


def _centre(i, j):
    return complex((i + 0.5) * CELL, (j + 0.5) * CELL)


@functools.lru_cache(maxsize=1)
def erfcx_table():
    """(E, F): complex arrays of shape (DEGREE+1, NCELL*NCELL), Taylor coefficients of
    e(t) = √π erfcx(t) and f(t) = 1 − t e(t) about the centre of cell i*NCELL + j."""
    E = np.zeros((DEGREE + 1, NCELL * NCELL), complex)
    F = np.zeros((DEGREE + 1, NCELL * NCELL), complex)
    with mpmath.workdps(TABLE_DPS):
        sp = mpmath.sqrt(mpmath.pi)
        for i in range(NCELL):
            for j in range(NCELL):
                tc = mpmath.mpc(*(mpmath.mpf(v) for v in ((i + 0.5) * CELL, (j + 0.5) * CELL)))
                e = [mpmath.erfc(tc) * mpmath.exp(tc * tc)]
                e.append(2 * tc * e[0] - 2 / sp)
                for k in range(1, DEGREE):
                    e.append((2 * tc * e[k] + 2 * e[k - 1]) / (k + 1))
                f = [1 - sp * tc * e[0]] + [-sp * (tc * e[k] + e[k - 1])
                                            for k in range(1, DEGREE + 1)]
                E[:, i * NCELL + j] = [complex(sp * v) for v in e]
                F[:, i * NCELL + j] = [complex(v) for v in f]
    return E, F


def _e_cell(i, j):
    """True for the cells that hold e (inside [0, E_CELLS]^2, |t| < 1.5: f = 1 − t e cancels
    little there), False for those that hold f (|t| ≥ 1: e = (1 − f)/t cancels little)."""
    return (i + 1) * CELL <= E_CELLS and (j + 1) * CELL <= E_CELLS


def _tuple(values):
    """A tuple literal of floats, wrapped within 100 characters (8-space continuation)."""
    text = "(" + ", ".join(number(v) for v in values) + ("," if len(values) == 1 else "") + ")"
    lines = textwrap.wrap(text, width=72, break_long_words=False, break_on_hyphens=False)
    return ("\n" + " " * 17).join(lines)


def _row(values):
    """``[...],`` of complex literals, 8-space indented, lines within 100 (also used by
    :mod:`~dafgen.codegen.bessel`)."""
    text = ", ".join(number(complex(v)) for v in values) + ","
    body = textwrap.wrap(text, width=92, break_long_words=False, break_on_hyphens=False)
    return ["    ["] + ["        " + line for line in body] + ["    ],"]


def _real_row(values):
    """``[...],`` of float literals, 8-space indented, lines within 100."""
    text = ", ".join(number(float(v)) for v in values) + ","
    body = textwrap.wrap(text, width=92, break_long_words=False, break_on_hyphens=False)
    return ["    ["] + ["        " + line for line in body] + ["    ],"]


def erfcx_code():
    """The code of the Taylor table and ``_erfcx_f`` (numpy only), shared by the one-piece
    and the several-piece routes (:mod:`~dafgen.codegen.special_pieces`)."""
    E, F = erfcx_table()
    P = F.copy()
    for i in range(NCELL):
        for j in range(NCELL):
            if _e_cell(i, j):
                P[:, i * NCELL + j] = E[:, i * NCELL + j]
    inv = number(1.0 / CELL)
    ne = round(E_CELLS / CELL)
    reach = number(float(REACH))
    out = ["", "", f"# Taylor coefficients (degree {DEGREE}) per cell of side {number(CELL)} of "
           f"[0, {reach}] x [0, {reach}] (index",
           f"# i*{NCELL} + j, centre ((i + 1/2) + (j + 1/2)i)*{number(CELL)}), "
           f"_ERFCX_P[k][cell] (dafgen/codegen/special.py,",
           f"# mpmath at {TABLE_DPS} digits): of e(t) = sqrt(pi)*erfcx(t) in the cells inside "
           f"[0, {number(E_CELLS)}]^2",
           "# (where f = 1 - t*e cancels little), of f(t) = 1 - t*e(t) in every other cell "
           "(|t| >= 1,",
           "# where e = (1 - f)/t cancels little).",
           "# Printed as real and imaginary parts (twice as compact; the sum is exact).",
           "_ERFCX_P = np.array(["]
    for k in range(DEGREE + 1):
        out += _real_row(P[k].real)
    out += ["]) + 1j * np.array(["]
    for k in range(DEGREE + 1):
        out += _real_row(P[k].imag)
    out += ["])", f"_ERFCX_C = np.array([complex((i + 0.5) * {number(CELL)}, (j + 0.5) * "
            f"{number(CELL)}) for i in range({NCELL})",
            f"                     for j in range({NCELL})])"]
    out += [
        "", "",
        "def _erfcx_f(t):",
        "    # (sqrt(pi)*erfcx(t), 1 - t*sqrt(pi)*erfcx(t)) for Re(t) >= 0: Taylor cells for",
        f"    # Re(t) < {reach}, |Im(t)| < {reach} (conjugate symmetry for Im(t) < 0); "
        "elsewhere",
        f"    # (|t| >= {reach}) the asymptotic series in 1/(2 t**2) (ASYMPTOTIC_BANDS; NaN "
        "stays NaN).",
        "    e = np.empty_like(t)",
        "    f = np.empty_like(t)",
        f"    near = (t.real < {reach}) & (np.abs(t.imag) < {reach})",
        "    m = np.flatnonzero(near)",
        "    if m.size:",
        "        u = t[m]",
        "        sg = np.where(u.imag < 0, -1.0, 1.0)",
        "        u.imag *= sg",
        f"        ix = (u.real * {inv}).astype(np.intp)",
        f"        iy = (u.imag * {inv}).astype(np.intp)",
        f"        c = ix * {NCELL} + iy",
        "        h = u - np.take(_ERFCX_C, c)",
        "        # Horner, one coefficient row gathered per step (no (degree, n) gather: it",
        "        # would not stay in cache)",
        f"        p = _ERFCX_P[{DEGREE}].take(c)",
        "        p *= h",
        f"        p += _ERFCX_P[{DEGREE - 1}].take(c)",
        f"        for k in range({DEGREE - 2}, -1, -1):",
        "            p *= h",
        "            p += _ERFCX_P[k].take(c)",
        "        with np.errstate(divide='ignore', invalid='ignore'):",
        "            ee = (1.0 - p) / u   # the f cells; the e cells (u may be 0) replaced below",
        f"        k = np.flatnonzero((ix < {ne}) & (iy < {ne}))   # the e cells",
        "        if k.size:",
        "            pk = p[k]",
        "            ee[k] = pk",
        "            p[k] = 1.0 - u[k] * pk",
        "        ee.imag *= sg",
        "        p.imag *= sg",
        "        e[m] = ee",
        "        f[m] = p",
        "    rest = np.flatnonzero(~near)   # the bands below, by |t|, taken off in turn",
        "    tr = t[rest]",
        "    with np.errstate(over='ignore'):   # |t| > 1.3e154: inf, the last band (intended)",
        "        a2r = tr.real * tr.real + tr.imag * tr.imag",
    ]

    def band(hi):
        if hi == math.inf:
            return ["    m = rest"]
        return [f"    b = a2r < {number(hi * hi)}", "    m = rest[b]", "    rest = rest[~b]",
                "    a2r = a2r[~b]"]

    for hi, n in ASYMPTOTIC_BANDS:
        coeffs = [float((-1) ** j * mpmath.fac2(2 * j + 1)) for j in range(n)]
        out += band(hi) + [
            "    if m.size:",
            "        with np.errstate(invalid='ignore'):   # NaN t gives NaN (documented)",
            "            v = 1.0 / t[m]",
            "        w = 0.5 * v * v",
            f"        p = w * {number(coeffs[-1])}",
            f"        p += {number(coeffs[-2])}",
            f"        for c in {_tuple(coeffs[-3::-1])}:",
            "            p *= w",
            "            p += c",
            "        q = w * p",
            "        e[m] = (1.0 - q) * v",
            "        f[m] = q",
        ]
    out += ["    return e, f"]
    return "\n".join(out)
