"""Cosine pothole, the paper's Eq. (33): smooth edges, r̃ = (1 − cos 2πξ)/2."""

from sympy import cos, pi

from dafgen import xi

r = (1 - cos(2 * pi * xi)) / 2
