"""Smooth settlement: r̃ = 3ξ² − 2ξ³, a level change with zero slope at both ends.

E.g. a settled bridge approach: the road ends depth lower than it starts (depth > 0;
depth < 0 is a rise). The slope is continuous everywhere, the curvature jumps at the ends.
"""

from dafgen import xi

r = 3 * xi**2 - 2 * xi**3
