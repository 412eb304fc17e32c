"""Input checks shared by the vehicle runtime: each raises a ValueError that names the
parameter and the rule it breaks (SI units: lengths m, speeds m/s)."""

import numpy as np

__all__ = ["finite_array", "check_shape", "check_axle_positions", "positive"]


def finite_array(name, value, ndim=None, dtype=float):
    """``value`` as a finite numpy array (ValueError naming ``name`` otherwise)."""
    try:
        arr = np.array(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric ({dtype.__name__}); got {value!r}") from exc
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-dimensional; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf; every entry must be a finite number")
    return arr


def check_shape(name, arr, shape, why):
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape} ({why}); got {arr.shape}")


def check_axle_positions(axle_positions, m):
    l_pos = finite_array("axle_positions", np.atleast_1d(axle_positions), ndim=1)
    if l_pos.shape != (m,):
        raise ValueError(
            f"axle_positions must have one entry per contact point (m = {m}); "
            f"got {l_pos.size}"
        )
    if l_pos[0] != 0.0:
        raise ValueError(
            f"axle_positions must start at 0 (l_1 = 0 is the first contact point, the "
            f"reference of Eq. 1); got l_1 = {l_pos[0]!r} m"
        )
    if np.any(np.diff(l_pos) < 0):
        raise ValueError(
            "axle_positions must be increasing (l_i is the distance from the first contact "
            f"point, which meets the pothole first); got {l_pos.tolist()} m"
        )
    return l_pos


def positive(name, value):
    arr = finite_array(name, value)
    if np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0 (got min {arr.min()!r}); a pothole is passed "
                         "forward at a positive speed over a positive width")
    return arr
