"""The generator's error type and its one-line description of unexpected exceptions.

A module of its own so that every stage (:mod:`dafgen.codegen.limits`,
:mod:`dafgen.codegen.safe_expr`, ...) can raise :class:`ShapeError` without importing
another stage; ``ShapeError`` and ``describe`` stay importable from
:mod:`dafgen.codegen.safe_expr` as well.
"""

__all__ = ["ShapeError", "describe"]


class ShapeError(ValueError):
    """A shape file or expression breaks a rule; the message names file, line and rule.

    A ValueError subclass: the CLI prints it as one ``error:`` line and exits with status 2.
    """


def describe(exc):
    """An unexpected exception in one line, naming the generator stage where it was raised.

    Parameters
    ----------
    exc : BaseException
        The exception (its traceback is read to find the last frame in ``codegen/``).

    Returns
    -------
    str
        For example ``ZeroDivisionError in stage selfcheck (selfcheck.py:48): (no message)``;
        the first line of the message only, at most 200 characters.
    """
    import traceback

    stage = None
    for frame in traceback.extract_tb(exc.__traceback__):
        parts = frame.filename.replace("\\", "/").split("/")
        if len(parts) >= 2 and parts[-2] == "codegen" and parts[-1].endswith(".py"):
            stage = f"{parts[-1][:-3]} ({parts[-1]}:{frame.lineno})"
    first = (str(exc).splitlines() or [""])[0][:200] or "(no message)"
    return f"{type(exc).__name__} in stage {stage}: {first}" if stage else \
        f"{type(exc).__name__}: {first}"
