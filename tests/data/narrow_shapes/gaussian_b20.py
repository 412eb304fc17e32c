"""Narrow truncated Gaussian dip, σ = b/20: r̃ = (e^{−200(ξ−½)²} − e^{−50})/(1 − e^{−50})."""

from sympy import exp

from dafgen import xi

r = (exp(-200 * (xi - 1 / 2) ** 2) - exp(-50)) / (1 - exp(-50))
