"""Cosine pothole, the paper's Eq. (33): smooth edges, r̃ = (1 − cos 2πξ)/2."""

from dafgen import xi
from sympy import cos, pi

r = (1 - cos(2 * pi * xi)) / 2
