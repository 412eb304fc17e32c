"""Flat pothole with circular-arc edges: quarter ellipses, each over a fifth of the width."""

from sympy import Piecewise, Rational, sqrt

from dafgen import xi

e = Rational(1, 5)
r = Piecewise((sqrt(xi * (2 * e - xi)) / e, xi < e), (1, xi < 1 - e),
              (sqrt((1 - xi) * (2 * e - (1 - xi))) / e, True))
