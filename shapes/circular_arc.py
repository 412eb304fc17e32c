"""Circular-arc (semicircular) dip: r̃ = 2√(ξ(1 − ξ)); no elementary closed form of Φ."""

from dafgen import xi
from sympy import sqrt

r = 2 * sqrt(xi * (1 - xi))
