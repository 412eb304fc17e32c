"""Second-degree polynomial pothole, the paper's Eq. (A.5): r̃ = 4ξ − 4ξ²."""

from dafgen import xi

r = 4 * xi - 4 * xi**2
