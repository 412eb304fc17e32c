"""The short progress of ``dafgen generate``: one line per derived shape, with an estimate.

Derivation times are estimated from the last measured time of each shape (kept in the
output folder's cache, never committed) or, for a shape never derived there, from
:data:`DEFAULT_SECONDS` before the first shape and from the median of the shapes done
so far after it.
"""

import time

__all__ = ["DEFAULT_SECONDS", "Progress", "duration"]

DEFAULT_SECONDS = 25.0


def duration(seconds):
    """``seconds`` in words: ``"8 s"``, ``"3 min"``, ``"1.5 min"``.

    Parameters
    ----------
    seconds : float

    Returns
    -------
    str
    """
    if seconds < 90:
        return f"{max(seconds, 1):.0f} s"
    return f"{seconds / 60:.1f} min" if seconds < 600 else f"{seconds / 60:.0f} min"


def _first_clause(text):
    """``text`` up to its first comma outside parentheses."""
    depth = 0
    for i, c in enumerate(text):
        depth += (c == "(") - (c == ")")
        if c == "," and depth == 0:
            return text[:i]
    return text


class Progress:
    """Progress lines for the shapes to derive.

    Parameters
    ----------
    estimates : dict
        {shape name: estimated seconds} of the shapes to derive, in order.
    log : callable
        Where lines go (``print``).
    known : iterable of str
        The shapes whose estimate was measured in an earlier run.
    checked : bool
        Whether the gates run (``--check --force`` derives without them).
    """

    def __init__(self, estimates, log, known=(), checked=True):
        self.estimates = dict(estimates)
        self.verb = "derived and checked in" if checked else "derived (no gates) in"
        self.known = set(known)       # names whose estimate was measured before
        self.log = log
        self.done = 0
        self.spent = []
        self.start = time.perf_counter()

    def total(self):
        """The estimated seconds of all the shapes to derive."""
        return sum(self.estimates.values())

    def finished(self, name, seconds, method):
        """Report one derived shape, and the estimate of what is left.

        Parameters
        ----------
        name : str
            The shape.
        seconds : float
            Its derivation time (every gate included).
        method : str
            How Φ is computed (the build's method line).
        """
        self.done += 1
        self.spent.append(seconds)
        typical = sorted(self.spent)[len(self.spent) // 2]     # the median so far
        left = sum(v if n in self.known else typical
                   for n, v in list(self.estimates.items())[self.done:])
        tail = f"; about {duration(left)} left" if self.done < len(self.estimates) else ""
        short = _first_clause(method)
        self.log(f"[{self.done}/{len(self.estimates)}] {name}: {self.verb} "
                 f"{seconds:.1f} s ({short}){tail}")
