"""Truncated Gaussian dip, σ = b/5: r̃ = (e^{−(ξ−½)²/(2σ²)} − e^{−1/(8σ²)})/(1 − e^{−1/(8σ²)}).

Φ has no elementary closed form (it needs erf of a complex argument); dafgen builds it
by the special-function route (a scaled erfc evaluated in the module, docs/special_functions.md).
"""

from sympy import exp

from dafgen import xi

r = (exp(-25 * (xi - 1 / 2) ** 2 / 2) - exp(-25 / 8)) / (1 - exp(-25 / 8))
