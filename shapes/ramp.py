"""Ramp to a new level: r̃ = ξ, a straight grade change over the width b.

The road ends depth lower than it starts (depth > 0: a drop, e.g. a faulted joint taken
over its fault width; depth < 0: a rise). A vertical step is the limit b → 0; a point
contact would meet an infinite slope there, so model a faulted joint as a ramp over the
fault width or with a tire footprint (``footprint=`` L), which turns a step into a ramp
of length L.
"""

from dafgen import xi

r = xi
