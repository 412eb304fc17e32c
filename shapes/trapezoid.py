"""Flat-bottomed trapezoidal pothole: ramps of a quarter width each, flat middle half."""

from sympy import Min

from dafgen import xi

r = Min(4 * xi, 1, 4 - 4 * xi)
