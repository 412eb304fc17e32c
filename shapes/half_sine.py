"""Half-sine pothole, the paper's Eq. (34): slope jumps at the edges, r̃ = sin πξ."""

from sympy import pi, sin

from dafgen import xi

r = sin(pi * xi)
