"""Input checks shared by the vehicle runtime: each raises a ValueError that names the
parameter and the rule it breaks (SI units: lengths m, speeds m/s)."""

import warnings

import numpy as np

__all__ = ["finite_array", "check_shape", "check_axle_positions", "positive", "UnitsWarning",
           "warn_implausible", "warn_feature_units", "DEPTH_LIMIT", "WIDTH_LIMIT",
           "SPEED_LIMIT"]

DEPTH_LIMIT = 0.5
"""Largest plausible |depth| [m] of a pothole or bump (a deeper one is a depth in mm or cm
read as m)."""
WIDTH_LIMIT = 20.0
"""Largest plausible feature width [m]."""
SPEED_LIMIT = 70.0
"""Largest plausible vehicle speed [m/s] (252 km/h; a larger one is a km/h read as m/s)."""


class UnitsWarning(UserWarning):
    """An input whose size suggests other units than the SI ones dafgen takes.

    A depth in mm read as m, a speed in km/h read as m/s: the computation goes on with the
    value as given, and the one-line message names the fix. The CLI prints it as one line.
    """


def warn_implausible(name, value, limit, unit, fix, where="", stacklevel=3):
    """Warn once (:class:`UnitsWarning`) when any of ``value`` exceeds ``limit`` in size.

    NaN entries are left to the finite checks.

    Parameters
    ----------
    name : str
        The parameter as the user wrote it (``"depth"``, ``"--speed"``, ``"column
        speed_limit"``).
    value : array_like
        The value(s), numeric.
    limit : float
        The largest plausible size of |value| in SI units.
    unit : str
        Its SI unit (``"m"``).
    fix : str
        What to do if it was meant in other units (``"depth is in metres: 20 mm is 0.02"``).
    where : str
        An optional file/row prefix of the message.
    stacklevel : int
        As in :func:`warnings.warn` (3: the caller of the function that calls this one).

    Returns
    -------
    bool
        True if it warned.
    """
    arr = np.abs(np.asarray(value, dtype=float))
    big = arr[np.isfinite(arr) & (arr > limit)]
    if big.size == 0:
        return False
    lead = f"{where}: " if where else ""
    warnings.warn(f"{lead}{name} = {float(big.max()):.6g} {unit} is over {limit:g} {unit}, "
                  f"implausible in SI units; {fix}", UnitsWarning, stacklevel=stacklevel)
    return True


def _largest(value, signed=False):
    """max |value| (``signed``: max value) over the finite entries; 0 if none, or if the
    value is not numbers (strings, booleans, objects: left to the input checks)."""
    try:
        raw = np.asarray(value)
        if raw.dtype.kind not in "iufc":
            return 0.0
        arr = np.asarray(raw.real, dtype=float) if signed else np.abs(raw).astype(float)
    except (TypeError, ValueError):
        return 0.0
    arr = arr[np.isfinite(arr)]
    return float(arr.max()) if arr.size else 0.0


def warn_feature_units(depth=None, width=None, speed=None, where="", stacklevel=2):
    """The implausible-units warnings of a road feature and its speeds (issue 19 item 1).

    One :class:`UnitsWarning` line per parameter that exceeds its limit: |depth| over
    :data:`DEPTH_LIMIT` (0.5 m), width over :data:`WIDTH_LIMIT` (20 m), speed over
    :data:`SPEED_LIMIT` (70 m/s), each naming the fix (e.g. "speed is in m/s: 100 km/h is
    27.8 m/s"). The computation goes on with the values as given. Used by
    :meth:`dafgen.Vehicle.pothole` (every path) and meant for every entry point that takes
    a depth, width or speed.

    Parameters
    ----------
    depth, width, speed : array_like, optional
        The values as the user gave them [m, m, m/s]; None skips that check.
    where : str
        Optional prefix of the message (a file and row, a CLI flag).
    stacklevel : int
        Which frame the warning names, counted from the caller of this function (1: that
        caller; 2, the default: its caller, e.g. the user's call of the entry point).

    Returns
    -------
    int
        The number of warnings issued (0 to 3).
    """
    n = 0
    if depth is not None and _largest(depth) > DEPTH_LIMIT:
        d = _largest(depth)
        n += warn_implausible("depth", depth, DEPTH_LIMIT, "m",
                              f"depth is in metres: {d:g} mm is {d / 1000:g} m, {d:g} cm is "
                              f"{d / 100:g} m", where, stacklevel + 2)
    if width is not None and _largest(width, signed=True) > WIDTH_LIMIT:
        b = _largest(width, signed=True)
        n += warn_implausible("width", width, WIDTH_LIMIT, "m",
                              f"width is in metres: {b:g} mm is {b / 1000:g} m, {b:g} cm is "
                              f"{b / 100:g} m", where, stacklevel + 2)
    if speed is not None and _largest(speed, signed=True) > SPEED_LIMIT:
        v = _largest(speed, signed=True)
        n += warn_implausible("speed", speed, SPEED_LIMIT, "m/s",
                              f"speed is in m/s: {v:g} km/h is {v / 3.6:.3g} m/s", where,
                              stacklevel + 2)
    return n


def finite_array(name, value, ndim=None, dtype=float):
    """``value`` as a finite numpy array (ValueError naming ``name`` otherwise).

    One rule for every numeric input of the runtime: ints and floats (Python or numpy, in
    scalars, lists or arrays) are accepted; refused with a one-line ValueError are None,
    booleans (True is not a number of kg or m), strings (even numeric ones such as "5":
    parse them yourself), other objects, masked arrays with masked entries, NaN and inf,
    and, when a real array is asked for (``dtype=float``), complex values with a non-zero
    imaginary part (it is never dropped silently; a complex array whose imaginary parts are
    all exactly 0 is read as real).

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : array_like
        The input.
    ndim : int, optional
        The required number of dimensions.
    dtype : type
        ``float`` (default) or ``complex``.

    Returns
    -------
    ndarray
        A new array of ``dtype``, every entry finite.
    """
    if value is None:
        raise ValueError(f"{name} is missing (None); it must be a finite number or an array "
                         "of finite numbers")
    if np.ma.isMaskedArray(value):
        if np.any(np.ma.getmaskarray(value)):
            raise ValueError(f"{name} has masked entries; fill or remove them (a mask is "
                             "never ignored)")
        value = np.ma.getdata(value)
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number or a rectangular array of numbers; "
                         f"{_short(value)} is not ({exc})") from None
    kind = raw.dtype.kind
    if kind == "O":
        for x in raw.flat:
            if x is None or isinstance(x, (str, bytes, bool, np.bool_)):
                kind = "U" if isinstance(x, (str, bytes)) else ("b" if x is not None else "N")
                break
    if kind == "N":
        raise ValueError(f"{name} contains None; every entry must be a finite number")
    if kind == "b":
        raise ValueError(f"{name} must be numbers, not booleans; got {_short(value)}")
    if kind in "USV":
        raise ValueError(f"{name} must be numbers, not strings (convert them first, e.g. "
                         f"float(text)); got {_short(value)}")
    if kind == "c" and dtype is float:
        if np.any(raw.imag != 0):
            raise ValueError(f"{name} must be real; it has non-zero imaginary parts (largest "
                             f"|Im| = {float(np.max(np.abs(raw.imag))):.3g}), which would be "
                             "dropped")
        raw = raw.real
    try:
        arr = np.array(raw, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric ({dtype.__name__}); got {_short(value)}") \
            from exc
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-dimensional; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf; every entry must be a finite number")
    return arr


def _short(value, n=60):
    """A short repr for messages (numpy scalars shown as plain numbers)."""
    if isinstance(value, np.generic):
        value = value.item()
    text = repr(value)
    return text if len(text) <= n else text[: n - 1] + "…"


def num(x):
    """A plain Python number for messages (no ``np.float64(5.0)`` reprs).

    Parameters
    ----------
    x : number
        A Python or numpy scalar.

    Returns
    -------
    number
        ``x.item()`` for a numpy scalar, else ``x``.
    """
    return x.item() if isinstance(x, np.generic) else x


def check_shape(name, arr, shape, why):
    """Refuse an array of the wrong shape (ValueError naming ``name``, the rule and the shape).

    Parameters
    ----------
    name : str
        The parameter's name.
    arr : ndarray
        The array.
    shape : tuple
        The required shape.
    why : str
        The rule, in words (e.g. "same size as M").
    """
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape} ({why}); got {arr.shape}")


def check_axle_positions(axle_positions, m):
    """Validated axle positions l_i [m]: m finite values, l_1 = 0, non-decreasing.

    Parameters
    ----------
    axle_positions : array_like
        Distance [m] of each contact behind the first one.
    m : int
        The number of contacts.

    Returns
    -------
    ndarray
        (m,) float array.
    """
    l_pos = finite_array("axle_positions", np.atleast_1d(axle_positions), ndim=1)
    if l_pos.shape != (m,):
        raise ValueError(
            f"axle_positions must have one entry per contact point (m = {m}); "
            f"got {l_pos.size}"
        )
    if l_pos[0] != 0.0:
        raise ValueError(
            f"axle_positions must start at 0 (l_1 = 0 is the first contact point, the "
            f"reference of Eq. 1); got l_1 = {l_pos[0].item()!r} m"
        )
    if np.any(np.diff(l_pos) < 0):
        raise ValueError(
            "axle_positions must be increasing (l_i is the distance from the first contact "
            f"point, which meets the pothole first); got {l_pos.tolist()} m"
        )
    return l_pos


def positive(name, value):
    """``value`` as a finite array of values > 0 (ValueError naming ``name`` otherwise).

    Parameters
    ----------
    name : str
        The parameter's name (``"speed"``, ``"width"``).
    value : array_like
        The input (the rules of :func:`finite_array`).

    Returns
    -------
    ndarray
        Float array, every entry finite and > 0.
    """
    arr = finite_array(name, value)
    if np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0 (got min {arr.min().item()!r}); a pothole is "
                         "passed forward at a positive speed over a positive width")
    return arr
