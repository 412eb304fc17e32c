"""Content stamps: each generated module's header says what it was made from.

The third header line of every generated shape module is ::

    # dafgen-stamp: shape <16 hex> generator <16 hex>

* ``shape`` is the SHA-256 (first 16 hex digits) of the shape file's text (line endings
  normalized to ``\\n``) and of the label the header names it by (``shapes/cosine.py``);
* ``generator`` is :func:`generator_hash`: the SHA-256 of every module of
  :mod:`dafgen.codegen` except the orchestration (``generate.py``, ``progress.py``,
  ``switch.py`` and this file, which never change a module's bytes), of the templates,
  and of the installed versions of the packages whose output the bytes depend on
  (:data:`BYTE_VERSIONS`, pinned in ``constraints.txt``).

``dafgen generate`` reuses a module whose stamp matches and whose bytes match the digest
recorded for it in the package's ``MANIFEST``, without deriving it again; ``--force``
derives every shape and reruns every gate. ``dafgen generate --check`` uses the same two
tests to report a stale (stamp differs) or hand-edited (digest differs) module in seconds;
``--check --force`` regenerates everything in memory and compares bytes.
"""

import functools
import hashlib
from pathlib import Path

__all__ = ["STAMP_MARK", "BYTE_VERSIONS", "hashed_files", "generator_hash", "source_hash",
           "stamp_line", "read_stamp", "digest", "current_module"]

STAMP_MARK = "# dafgen-stamp: "
BYTE_VERSIONS = ("sympy", "mpmath", "numpy", "scipy", "jinja2")
NOT_HASHED = ("generate.py", "stamp.py", "progress.py", "switch.py")
DIGEST_CHARS = 32
HEX = 16


def _version(package):
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(package)
    except PackageNotFoundError:
        return "absent"


def hashed_files():
    """The generator files :func:`generator_hash` covers, in hashing order.

    Returns
    -------
    list of pathlib.Path
        ``dafgen/codegen/*.py`` except :data:`NOT_HASHED`, then ``templates/*.j2``.
    """
    root = Path(__file__).parent
    files = sorted(p for p in root.glob("*.py") if p.name not in NOT_HASHED)
    return files + sorted((root / "templates").glob("*.j2"))


@functools.lru_cache(maxsize=None)
def generator_hash():
    """The generator's content hash (16 hex digits), computed once per process.

    Returns
    -------
    str
        SHA-256 over the names and bytes of ``dafgen/codegen/*.py`` (except
        :data:`NOT_HASHED`) and ``templates/*.j2``, and the versions of :data:`BYTE_VERSIONS`.
    """
    root = Path(__file__).parent
    h = hashlib.sha256()
    for path in hashed_files():
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(path.read_bytes().replace(b"\r\n", b"\n") + b"\0")
    for package in BYTE_VERSIONS:
        h.update(f"{package}=={_version(package)}\0".encode())
    return h.hexdigest()[:HEX]


def source_hash(text, label):
    """The content hash (16 hex digits) of one shape file's text under its header label.

    Parameters
    ----------
    text : str
        The shape file's text.
    label : str
        How the generated header names the file (for example ``shapes/cosine.py``).

    Returns
    -------
    str
    """
    data = f"{label}\0{text}".encode("utf-8").replace(b"\r\n", b"\n")
    return hashlib.sha256(data).hexdigest()[:HEX]


def stamp_line(text, label):
    """The header's stamp line for a shape file's ``text`` named ``label``.

    Parameters
    ----------
    text : str
        The shape file's text.
    label : str
        The header's name of the shape file.

    Returns
    -------
    str
        ``# dafgen-stamp: shape <16 hex> generator <16 hex>`` (no newline).
    """
    return f"{STAMP_MARK}shape {source_hash(text, label)} generator {generator_hash()}"


def read_stamp(module_text):
    """The stamp line of a generated module's text (within its first 5 lines), or None.

    Parameters
    ----------
    module_text : str
        The text of a generated module.

    Returns
    -------
    str or None
    """
    for line in module_text.splitlines()[:5]:
        if line.startswith(STAMP_MARK):
            return line.rstrip()
    return None


def digest(text):
    """The manifest digest of a module's text (line endings normalized to ``\\n``).

    Parameters
    ----------
    text : str or bytes
        The module's text or bytes.

    Returns
    -------
    str
        The first :data:`DIGEST_CHARS` hex digits of its SHA-256.
    """
    data = text.encode("utf-8") if isinstance(text, str) else bytes(text)
    return hashlib.sha256(data.replace(b"\r\n", b"\n")).hexdigest()[:DIGEST_CHARS]


def current_module(path, manifest, source_text, label):
    """The text of the generated module at ``path`` if it is current, else why not.

    Current means: its stamp line is the one :func:`stamp_line` gives for the shape file now
    (same shape text and label, same generator), and its bytes match the digest recorded for
    it in the package's ``MANIFEST``.

    Parameters
    ----------
    path : path-like
        The generated module (``generated/cosine.py``).
    manifest : dict or None
        The package's MANIFEST ({file name: digest}), None if it has none.
    source_text : str
        The shape file's text now.
    label : str
        The header's name of the shape file.

    Returns
    -------
    (str, None) or (None, str)
        The module's text, or None and the reason (for ``--check``'s list).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError:
        return None, "missing"
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return None, "not UTF-8 text"
    if read_stamp(text) != stamp_line(source_text, label):
        return None, "stale: its stamp differs, the shape file or the generator changed"
    if manifest is None or manifest.get(path.name) != digest(data):
        return None, "does not match its manifest digest: hand-edited?"
    return text, None
