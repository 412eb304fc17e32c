"""Flat-bottomed trapezoidal pothole: ramps of a quarter width each, flat middle half."""

from dafgen import xi
from sympy import Min

r = Min(4 * xi, 1, 4 - 4 * xi)
