"""Flat-bottomed pothole with Gaussian edges: half-Gaussian ramps (σ = b/10) on the outer
quarters, reaching the full depth with zero slope at ξ = ¼ and ¾; flat in between."""

from sympy import Piecewise, exp

from dafgen import xi

low = exp(-50 / 16)
left = (exp(-50 * (xi - 1 / 4) ** 2) - low) / (1 - low)
right = (exp(-50 * (xi - 3 / 4) ** 2) - low) / (1 - low)
r = Piecewise((left, xi < 1 / 4), (1, xi < 3 / 4), (right, True))
