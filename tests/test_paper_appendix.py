"""The paper's Appendix A formulas against dafgen and against direct quadrature.

Conventions: A.3 and A.4 use the [0, 2π] domain with γ' = λb/(2πv) (Eq. A.1), so
Φ_[0,1](γ) = Φ_[0,2π](γ/2π); A.6 and A.8 use [0, 1] directly. The printed A.8 is wrong:
its last coefficient 24 must be 12. The printed form has a double pole at γ = 0
(contradicting the paper's own remark Φ_p4(0) = 0) and disagrees with quadrature of A.7.
"""

import mpmath
import numpy as np
import pytest

from dafgen import daf

pi = mpmath.pi


def paper_cosine(g):           # A.3 in γ' = γ / 2π
    gp = g / (2 * pi)
    return -(1 - mpmath.exp(2 * pi * gp)) / (2 * (gp**2 + 1))


def paper_half_sine(g):        # A.4 in γ' = γ / 2π
    gp = g / (2 * pi)
    return 2 * gp * (1 + mpmath.exp(2 * pi * gp)) / (4 * gp**2 + 1)


def paper_poly2(g):            # A.6
    return 4 / g * ((1 + mpmath.exp(g)) + 2 * (1 - mpmath.exp(g)) / g)


def paper_poly4(g, last=24):   # A.8 as printed (last = 24) or corrected (last = 12)
    e = mpmath.exp(g)
    return -32 / g**2 * ((1 - e) + 6 * (1 + e) / g + last * (1 - e) / g**2)


SHAPES = {  # the paper's shape functions on [0, 1] (Eqs. 33, 34, A.5, A.7)
    "cosine": lambda x: (1 - mpmath.cos(2 * pi * x)) / 2,
    "half_sine": lambda x: mpmath.sin(pi * x),
    "poly2": lambda x: 4 * x - 4 * x**2,
    "poly4": lambda x: (2 * x - 1) ** 4 - 2 * (2 * x - 1) ** 2 + 1,
}


def quad(name, g):
    return g * mpmath.quad(lambda x: mpmath.exp(g * (1 - x)) * SHAPES[name](x), [0, 0.5, 1])


POINTS = [0.7 + 0.2j, -3 + 4j, 2j, -12.5 + 0.1j, 5 - 9j, -40 + 30j]


@pytest.mark.parametrize("name, formula", [("cosine", paper_cosine),
                                           ("half_sine", paper_half_sine),
                                           ("poly2", paper_poly2)])
def test_paper_formula_agrees(name, formula):
    mod = daf(name)
    with mpmath.workdps(50):
        for z in POINTS:
            g = mpmath.mpc(z)
            ref = quad(name, g)
            assert abs(formula(g) - ref) < 1e-40 * abs(ref)
            assert abs(complex(mod.phi(z)) - complex(ref)) < 1e-14 * abs(complex(ref))


def test_poly4_printed_formula_is_wrong_and_12_is_right():
    mod = daf("poly4")
    with mpmath.workdps(50):
        for z in POINTS:
            g = mpmath.mpc(z)
            ref = quad("poly4", g)
            printed = paper_poly4(g, last=24)
            corrected = paper_poly4(g, last=12)
            assert abs(printed - ref) > 1e-3 * abs(ref)           # printed A.8 is off
            assert abs(corrected - ref) < 1e-40 * abs(ref)        # 12 instead of 24 is exact
            assert abs(complex(mod.phi(z)) - complex(ref)) < 1e-14 * abs(complex(ref))
        # The printed form blows up like 384/γ² at 0, the true Φ vanishes like (8/15)γ.
        small = mpmath.mpf("1e-6")
        assert abs(paper_poly4(small, 24)) > 1e13
        assert abs(paper_poly4(small, 12) / small - mpmath.mpf(8) / 15) < 1e-6
    assert mod.phi(0) == 0 and abs(mod.phi(1e-6) / 1e-6 - 8 / 15) < 1e-6


def test_paper_convention_scaling():
    """Φ_[0,1](γ) = Φ_[0,2π](γ/2π): at γ = 2πi (A.3's removable point γ' = i) dafgen
    matches the limit of the paper's formula."""
    mod = daf("cosine")
    with mpmath.workdps(50):
        limit = mpmath.limit(lambda t: paper_cosine(2 * pi * (1j + t)), 0)
    assert abs(complex(mod.phi(2j * np.pi)) - complex(limit)) < 1e-15 * abs(complex(limit))
