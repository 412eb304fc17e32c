"""Fourth power of the half-sine: very smooth edges (r̃, r̃′, r̃″, r̃‴ vanish), r̃ = sin⁴ πξ."""

from dafgen import xi
from sympy import pi, sin

r = sin(pi * xi) ** 4
