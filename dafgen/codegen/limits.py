"""Resource limits of the generator: bounds checked at parse time, and a time limit per stage.

A shape is one expression, but an expression can ask for unbounded work:
``xi*(1-xi)*9**9**9`` makes sympy compute a 370-million-digit integer, and
``(xi*(1-xi))**(10**6)`` a polynomial of degree two million. Such work happens in C (big
integers) or in long sympy loops, so two mechanisms stop it:

* **Parse-time bounds** (:mod:`dafgen.codegen.safe_expr` applies them, before any sympy
  arithmetic on the offending value): at most ``MAX_NODES`` syntax nodes per expression
  and ``MAX_DEPTH`` levels of nesting; every number, literal or computed from literals,
  has at most ``MAX_DIGITS`` decimal digits in its numerator and denominator; a float
  literal must be finite; a numeric exponent has numerator and denominator of magnitude at
  most ``MAX_EXPONENT``.
* **A time limit per stage**: :func:`time_limit` is a context manager that stops the code
  inside it after ``seconds`` of wall-clock time, with a :class:`ShapeError` naming the
  stage, the shape and the limit. It uses ``signal.setitimer`` and so works only in the
  main thread of a POSIX process (elsewhere it does nothing; the parse-time bounds still
  hold); limits nest (the tightest deadline wins, and the message names the stage whose
  limit was hit). The interrupt is an exception derived from ``BaseException``, so that
  library code catching ``Exception`` cannot swallow it; if it is swallowed anyway, the
  stage still ends in the same error when it returns, and the interrupt is repeated every
  ``REFIRE`` seconds meanwhile. Code that runs inside one C call (a single huge integer
  power) cannot be interrupted: that is what the parse-time bounds are for.

Default limits (seconds): ``PARSE_SECONDS`` for reading one shape file or expression,
``VALIDATE_SECONDS`` for checking its rules, ``BUILD_SECONDS`` for the whole derivation of
one shape (``dafgen generate --time-limit`` changes it). For reference, the slowest
library shape takes 3 s and ``Abs(sin(4*pi*xi))`` 10 s on a 2-core machine.

For the stages in :mod:`dafgen.codegen.build` (owned elsewhere), the intended use is::

    from dafgen.codegen.limits import time_limit
    with time_limit(120, "closed form", where=str(source.path)):
        cf = closed_form(valid.pieces)
"""

import signal
import threading
import time
from contextlib import contextmanager

from dafgen.codegen.errors import ShapeError

MAX_NODES = 2000
MAX_DEPTH = 100
MAX_DIGITS = 60
MAX_EXPONENT = 100

PARSE_SECONDS = 30.0
VALIDATE_SECONDS = 120.0
BUILD_SECONDS = 600.0
REFIRE = 2.0

__all__ = ["MAX_NODES", "MAX_DEPTH", "MAX_DIGITS", "MAX_EXPONENT", "PARSE_SECONDS",
           "VALIDATE_SECONDS", "BUILD_SECONDS", "time_limit", "available"]


class _Expired(BaseException):
    """Raised by the SIGALRM handler inside the stage whose deadline passed."""

    def __init__(self, frame):
        super().__init__(frame.stage)
        self.frame = frame


class _Frame:
    def __init__(self, seconds, stage, where):
        self.seconds = seconds
        self.stage = stage
        self.where = where
        self.start = time.monotonic()
        self.deadline = self.start + seconds
        self.fired = False

    def error(self):
        lead = f"{self.where}: " if self.where else ""
        return ShapeError(f"{lead}stage '{self.stage}' exceeded its time limit of "
                          f"{self.seconds:g} s and was stopped (the expression is too costly "
                          "to derive; simplify it, or raise the limit with "
                          "`dafgen generate --time-limit SECONDS`)")


_stack = []
_saved = {}


def available():
    """True where :func:`time_limit` can interrupt (POSIX, main thread)."""
    return hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()


def _arm():
    if not _stack:
        signal.setitimer(signal.ITIMER_REAL, 0)
        return
    delay = min(f.deadline for f in _stack) - time.monotonic()
    signal.setitimer(signal.ITIMER_REAL, max(delay, 1e-3))


def _handler(signum, frame):
    now = time.monotonic()
    due = [f for f in _stack if f.deadline <= now + 1e-3]
    if not due:
        _arm()
        return
    target = min(due, key=lambda f: (f.deadline, -_stack.index(f)))
    target.fired = True
    target.deadline = now + REFIRE       # repeat if the interrupt is swallowed
    _arm()
    raise _Expired(target)


@contextmanager
def time_limit(seconds, stage, where=""):
    """Run the body with a wall-clock limit; on expiry raise ShapeError naming ``stage``.

    ``seconds`` None or <= 0 means no limit. Nesting is allowed. Outside the main thread,
    or without ``signal.setitimer``, the body runs without a limit."""
    if seconds is None or seconds <= 0 or not available():
        yield
        return
    frame = _Frame(float(seconds), stage, where)
    if not _stack:
        _saved["handler"] = signal.signal(signal.SIGALRM, _handler)
        _saved["timer"] = signal.getitimer(signal.ITIMER_REAL)
        _saved["start"] = time.monotonic()
    _stack.append(frame)
    _arm()
    expired = None
    try:
        yield
    except _Expired as exc:
        if exc.frame is not frame:
            raise
        expired = exc
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        _stack.remove(frame)
        if _stack:
            _arm()
        else:
            signal.signal(signal.SIGALRM, _saved.pop("handler"))
            left, interval = _saved.pop("timer")
            if left > 0:     # someone else's timer was running: give it back what is left
                used = time.monotonic() - _saved["start"]
                signal.setitimer(signal.ITIMER_REAL, max(left - used, 1e-3), interval)
            _saved.pop("start", None)
    if expired is not None or frame.fired:
        raise frame.error() from None
