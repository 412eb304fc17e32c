"""Circular-arc (semicircular) dip: r̃ = 2√(ξ(1 − ξ)); no elementary closed form of Φ."""

from sympy import sqrt

from dafgen import xi

r = 2 * sqrt(xi * (1 - xi))
