"""Triangular (V-shaped) pothole: straight ramps down to the deepest point at mid-width."""

from dafgen import xi
from sympy import Abs

r = 1 - Abs(2 * xi - 1)
