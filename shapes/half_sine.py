"""Half-sine pothole, the paper's Eq. (34): slope jumps at the edges, r̃ = sin πξ."""

from dafgen import xi
from sympy import pi, sin

r = sin(pi * xi)
