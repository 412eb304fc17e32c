"""Fourth power of the half-sine: very smooth edges (r̃, r̃′, r̃″, r̃‴ vanish), r̃ = sin⁴ πξ."""

from sympy import pi, sin

from dafgen import xi

r = sin(pi * xi) ** 4
