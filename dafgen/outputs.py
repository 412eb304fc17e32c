"""Output files written whole or not at all, never over an input, never leaving debris.

Every file dafgen writes goes through here.

* :class:`AtomicFile` / :func:`atomic_write_text`: the data go to a temporary file in the
  destination folder, then :func:`os.replace` moves it into place, so a reader (or a killed
  run) sees the old file or the new one, never half of one. The temporary file is removed on
  every exit path that Python sees (return, exception, Ctrl-C / KeyboardInterrupt).
* Temporary names are ``.<name>.<pid>.<random>.tmp`` (``<name>`` the destination's file
  name, ``<pid>`` the writing process), and the writer holds an exclusive ``flock`` on the
  temporary file while it exists. A run that is killed outright (``kill -9``, a power cut)
  leaves its temporary files; the next :class:`AtomicFile` for the same destination removes
  them (:func:`remove_stale_temps`), but only the *provably* stale ones: the pid in the name
  is no longer a live process on this machine AND nobody holds the lock. A temporary file of
  a run still going is never touched.
* :func:`refuse_overwriting_inputs`: a one-line :class:`OutputError` when an output path is
  an input file (same real path, or the same file through a hard link).
* :func:`check_output_folder`: a one-line :class:`OutputError` when an output's folder does
  not exist (nested or not) or is not a folder.

Errors are :class:`OutputError`, a ValueError: the command line prints them as one line with
exit status 2.
"""

from __future__ import annotations

import os
import re
import secrets

__all__ = ["atomic_write_text", "AtomicFile", "OutputError", "check_output_folder",
           "refuse_overwriting_inputs", "remove_stale_temps", "same_file", "temp_name_pattern"]


class OutputError(ValueError):
    """An output path that cannot be used (the message names the path and the rule)."""


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def temp_name_pattern(name):
    """The regular expression of :class:`AtomicFile`'s temporary names for destination file
    name ``name``; group ``pid`` is the writer's process id.

    Parameters
    ----------
    name : str
        The destination's file name (no folder).

    Returns
    -------
    re.Pattern
    """
    return re.compile(r"^\." + re.escape(name) + r"\.(?P<pid>[0-9]+)\.[0-9a-f]{8,}\.tmp$")


def _pid_alive(pid):
    if pid <= 0:
        return True  # not a process id we could have written: never call it stale
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # alive, another user's
    except OSError:
        return True
    return True


def _lock_free(path):
    """True when nobody holds the writer's lock on ``path`` (a stale file: remove it)."""
    import fcntl

    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return True
    finally:
        os.close(fd)


def remove_stale_temps(path):
    """Remove the temporary files that killed runs left for destination ``path``.

    A file ``.<name>.<pid>.<random>.tmp`` beside ``path`` is stale when process ``pid`` is
    not alive and no process holds the writer's exclusive lock on it; only those are removed.
    Files of the old naming (without a pid) are left alone: nothing proves them stale.

    Parameters
    ----------
    path : str or os.PathLike
        The destination file (it need not exist; its folder must).

    Returns
    -------
    list of str
        The paths removed.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    pattern = temp_name_pattern(os.path.basename(path))
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for entry in names:
        m = pattern.match(entry)
        if not m or _pid_alive(int(m.group("pid"))):
            continue
        full = os.path.join(folder, entry)
        if not os.path.isfile(full) or os.path.islink(full) or not _lock_free(full):
            continue
        try:
            os.unlink(full)
            removed.append(full)
        except OSError:
            pass
    return removed


class AtomicFile:
    """A destination written whole or not at all.

    ``with AtomicFile(path) as tmp:`` write to the path ``tmp`` (a temporary file in the
    destination's folder, locked by this process); on a normal exit it becomes ``path``
    (:func:`os.replace`, the usual file mode), on an exception it is removed. Stale temporary
    files of ``path`` left by killed runs are removed on entry (:func:`remove_stale_temps`).
    :meth:`open` / :meth:`commit` / :meth:`discard` do the same in steps.

    Parameters
    ----------
    path : str or os.PathLike
        The destination file. Its folder must exist (:class:`OutputError` otherwise).
    """

    def __init__(self, path):
        from pathlib import Path

        self.path = Path(path)
        self.tmp = None
        self._fd = None
        self.removed_stale = []

    def open(self):
        """Create the locked temporary file; returns its path (a :class:`pathlib.Path`)."""
        import fcntl
        from pathlib import Path

        check_output_folder(self.path)
        folder = self.path.parent if str(self.path.parent) else Path(".")
        self.removed_stale = remove_stale_temps(self.path)
        for _ in range(100):
            name = f".{self.path.name}.{os.getpid()}.{secrets.token_hex(6)}.tmp"
            tmp = folder / name
            try:
                fd = os.open(tmp, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o600)
            except FileExistsError:
                continue
            break
        else:  # pragma: no cover - 100 collisions of 48 random bits
            raise OutputError(f"{self.path}: cannot create a temporary file in {folder}")
        fcntl.flock(fd, fcntl.LOCK_EX)
        self._fd, self.tmp = fd, tmp
        return tmp

    def commit(self):
        """Move the temporary file into place (with the usual file mode) and unlock it."""
        try:
            os.chmod(self.tmp, 0o666 & ~_umask())  # O_CREAT 0600 above; outputs are ordinary
            os.replace(self.tmp, self.path)
        except BaseException:
            self.discard()
            raise
        self.tmp = None
        self._close()

    def discard(self):
        """Remove the temporary file (if any) and unlock it."""
        if self.tmp is not None:
            try:
                os.unlink(self.tmp)
            except FileNotFoundError:
                pass
            self.tmp = None
        self._close()

    def _close(self):
        if self._fd is not None:
            try:
                os.close(self._fd)
            except OSError:
                pass
            self._fd = None

    def __enter__(self):
        return self.open()

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.commit()
        else:
            self.discard()
        return False


def atomic_write_text(path, text):
    """Write ``text`` to ``path`` whole or not at all (UTF-8, ``\\n`` line ends).

    Parameters
    ----------
    path : str or os.PathLike
        The destination; its folder must exist (:class:`OutputError` otherwise).
    text : str
        The whole content.
    """
    with AtomicFile(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)


def check_output_folder(path, what=None):
    """Raise :class:`OutputError` unless the folder of output ``path`` exists as a folder.

    Parameters
    ----------
    path : str or os.PathLike
        An output file.
    what : str, optional
        How to name the output in the message (e.g. ``"--out"``); default the path itself.
    """
    path = os.fspath(path)
    folder = os.path.dirname(path) or "."
    label = f"{what} {path}" if what else path
    if os.path.isdir(path):
        raise OutputError(f"{label}: is a folder; give a file name")
    if not os.path.isdir(folder):
        # the nearest missing ancestor, so that 'nodir/sub/X' names 'nodir'
        missing, up = folder, os.path.dirname(folder)
        while up and up != missing and not os.path.isdir(up):
            missing, up = up, os.path.dirname(up)
        extra = f" ({missing} is missing)" if missing != folder else ""
        kind = "is not a folder" if os.path.exists(folder) else "does not exist"
        raise OutputError(f"{label}: the output folder {folder} {kind}{extra}; create it first")


def same_file(a, b):
    """True when paths ``a`` and ``b`` are the same file: the same real path (symbolic links
    and ``..`` resolved), or, both existing, the same inode (hard links).

    Parameters
    ----------
    a, b : str or os.PathLike

    Returns
    -------
    bool
    """
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (or cannot be reached): not the same file
        return False


def refuse_overwriting_inputs(outputs, inputs):
    """Raise :class:`OutputError` if an output path is one of the input files.

    Parameters
    ----------
    outputs : iterable of (label, path)
        Every file the run would write, e.g. ``("--out", "r.parquet")``,
        ``("CSV copy", "r.csv")``.
    inputs : iterable of (label, path)
        Every file the run reads, e.g. ``("the survey", "s.csv")``. None paths are skipped.

    Raises
    ------
    OutputError
        ``"<label> <path> is <input label> <input path>: an output never overwrites an
        input; choose another output name"``.
    """
    inputs = [(lab, os.fspath(p)) for lab, p in inputs if p is not None]
    for olab, opath in outputs:
        opath = os.fspath(opath)
        for ilab, ipath in inputs:
            if same_file(opath, ipath):
                raise OutputError(f"{olab} {opath} is {ilab} {ipath}: an output never "
                                  "overwrites an input; choose another output name")
