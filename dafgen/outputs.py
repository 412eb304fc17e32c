"""Output files written whole or not at all.

Every file dafgen writes goes through here: a temporary file in the destination folder,
then ``os.replace``, so a reader (or a killed run) sees the old file or the new one, never
half of one.
"""

import os
import tempfile


def atomic_write_text(path, text):
    """Write ``text`` to ``path`` whole or not at all (temp file in the folder + os.replace)."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.basename(path), dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # mkstemp makes 0600; give the usual file mode
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
