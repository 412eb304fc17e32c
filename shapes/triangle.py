"""Triangular (V-shaped) pothole: straight ramps down to the deepest point at mid-width."""

from sympy import Abs

from dafgen import xi

r = 1 - Abs(2 * xi - 1)
