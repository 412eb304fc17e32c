"""Fourth-degree polynomial pothole, the paper's Eq. (A.7): smooth edges, r̃ = 16ξ²(1 − ξ)²."""

from dafgen import xi

r = (2 * xi - 1) ** 4 - 2 * (2 * xi - 1) ** 2 + 1
