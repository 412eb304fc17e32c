"""Narrow truncated Gaussian dip, σ = b/10: r̃ = (e^{−50(ξ−½)²} − e^{−12.5})/(1 − e^{−12.5})."""

from sympy import exp

from dafgen import xi

r = (exp(-50 * (xi - 1 / 2) ** 2) - exp(-50 / 4)) / (1 - exp(-50 / 4))
