"""The folder switch of ``dafgen generate``: the lock, the directory fsync, and the atomic
exchange of two folders (Linux ``renameat2(RENAME_EXCHANGE)``); see
:mod:`dafgen.codegen.generate` for how they make a write all or nothing.

Not part of the generator hash (:mod:`dafgen.codegen.stamp`): nothing here changes a
module's bytes.
"""

import os
from contextlib import contextmanager
from pathlib import Path

__all__ = []


@contextmanager
def _lock(out_dir):
    """Serialize generate runs on one output folder (flock on its parent folder)."""
    try:
        import fcntl
    except ImportError:      # no flock (Windows): no serialization
        yield
        return
    parent = Path(out_dir).resolve().parent
    if not parent.is_dir():     # --check of a folder that does not exist: nothing to lock
        yield
        return
    fd = os.open(parent, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            print(f"waiting for another `dafgen generate` on {out_dir} ...", flush=True)
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _fsync_dir(path):
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _exchange(a, b):
    """Atomically swap two paths (Linux renameat2 RENAME_EXCHANGE); False if unsupported."""
    if os.environ.get("DAFGEN_TEST_NO_EXCHANGE") == "1":
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                   ctypes.c_uint]
    at_fdcwd, rename_exchange = -100, 2
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    import errno

    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, getattr(errno, "EOPNOTSUPP", -1)):
        return False
    raise OSError(err, os.strerror(err), str(a))
