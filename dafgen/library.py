"""Look up generated DAF modules by name: ``dafgen.daf("cosine")``.

**Which library.** ``package="generated"`` (the default everywhere) is always the library
installed with dafgen: the ``generated/`` package next to the installed ``dafgen``
package (in site-packages for a regular install, in the source tree for
``pip install -e .``), found from dafgen's own location and loaded from that folder. The
working folder and the order of ``sys.path`` never change it: a user's own ``generated/``
(made by ``dafgen generate`` in a project folder) does not shadow it, even if the user
imported it as ``generated`` first (the library is then loaded under another module name).

**A user's package** (made by ``dafgen generate --out DIR``) is reached only by what is
passed as ``package``:

* a folder: an ``os.PathLike``, or a string with a path separator or starting with ``.`` or
  ``~`` (``"./generated"``, ``"/home/me/dafs"``); it is loaded from that folder under a
  private module name, so it never collides with the library or with another folder of
  the same name;
* any other string: an importable module name (``"my_dafs"``, found on ``sys.path``).
"""

import hashlib
import importlib
import importlib.util
import os
import sys
from pathlib import Path

__all__ = ["LIBRARY", "LibraryError", "library_path", "known_shapes", "daf"]

LIBRARY = "generated"
_ALIAS = "_dafgen_library"


class LibraryError(ValueError):
    """The generated package cannot be found or imported (one line, naming it)."""


def library_path():
    """The folder of the DAF library installed with dafgen.

    Returns
    -------
    pathlib.Path
        ``generated/`` beside the installed ``dafgen`` package (or where the editable
        install's finder maps it).

    Raises
    ------
    LibraryError
        The installed library is missing.
    """
    here = Path(__file__).parent       # this module lives in the installed dafgen package
    for base in (here.parent, here.resolve().parent):
        if (base / LIBRARY / "__init__.py").is_file():
            return base / LIBRARY
    for finder in sys.meta_path:     # an editable install's own finder (setuptools)
        if "editable" not in str(getattr(finder, "__module__", "")).lower():
            continue
        try:
            spec = finder.find_spec(LIBRARY, None)
        except Exception:        # a foreign finder: not ours to judge
            continue
        if spec is not None and spec.submodule_search_locations:
            return Path(list(spec.submodule_search_locations)[0])
    raise LibraryError(f"the DAF library installed with dafgen is missing (no {LIBRARY}/ "
                       f"beside {here}); reinstall dafgen, or run `dafgen generate` in its "
                       "source tree")


def _is_path(package):
    if isinstance(package, os.PathLike):
        return True
    seps = {"/", os.sep} | ({os.altsep} if os.altsep else set())
    return any(s in package for s in seps) or package.startswith((".", "~"))


def _load_folder(folder, name):
    """Import the package in ``folder`` as module ``name`` (once per process)."""
    init = folder / "__init__.py"
    mod = sys.modules.get(name)
    if mod is not None and Path(getattr(mod, "__file__", "") or "").resolve() == init.resolve():
        return mod
    spec = importlib.util.spec_from_file_location(name, init,
                                                  submodule_search_locations=[str(folder)])
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return mod


def _library_module():
    folder = library_path()
    init = (folder / "__init__.py").resolve()
    mod = sys.modules.get(LIBRARY)
    if mod is not None:
        if Path(getattr(mod, "__file__", "") or "").resolve() == init:
            return mod
        return _load_folder(folder, _ALIAS)     # a user's own `generated` was imported
    return _load_folder(folder, LIBRARY)


def _package(package):
    """(module, label) of the generated package ``package`` names."""
    if not isinstance(package, (str, os.PathLike)):
        raise LibraryError(f"package must be a name or a folder, got {type(package).__name__}")
    try:
        if not isinstance(package, os.PathLike) and package == LIBRARY:
            return _library_module(), "the installed library"
        if _is_path(package):
            folder = Path(package).expanduser().resolve()
            if not (folder / "__init__.py").is_file():
                raise LibraryError(f"generated package {os.fspath(package)!r}: {folder} has no "
                                   "__init__.py; make it with `dafgen generate --shapes DIR "
                                   "--out DIR`")
            digest = hashlib.sha256(str(folder).encode()).hexdigest()[:12]
            return _load_folder(folder, f"_dafgen_pkg_{digest}"), str(package)
        return importlib.import_module(package), package
    except LibraryError:
        raise
    except ImportError as exc:
        raise LibraryError(f"generated package {os.fspath(package)!r} cannot be imported "
                           f"({exc}); run `dafgen generate`") from None


def known_shapes(package=LIBRARY):
    """Names of the shapes in a generated package.

    Parameters
    ----------
    package : str or os.PathLike, optional
        ``"generated"`` (default): the library installed with dafgen; a folder (a path
        object, or a string with a path separator or starting with ``.``): a package made
        by ``dafgen generate --out DIR``; another string: an importable module name.

    Returns
    -------
    tuple of str

    Raises
    ------
    ValueError
        The package cannot be found or imported (a :class:`LibraryError`).
    """
    mod, _ = _package(package)
    return tuple(getattr(mod, "SHAPES", ()))


def daf(name, package=LIBRARY):
    """The generated module for shape ``name``: it has ``phi``, ``shape``, ``slope``.

    Parameters
    ----------
    name : str
        The shape's name (``"cosine"``).
    package : str or os.PathLike, optional
        Which generated package, as for :func:`known_shapes` (default: the installed
        library, whatever the working folder holds).

    Returns
    -------
    module
        The generated module (``phi(gamma)``, ``phi_partial(gamma, s)``, ``shape(xi)``,
        ``slope(xi)``, ``NAME``, ``END_LEVEL``, ...).

    Raises
    ------
    ValueError
        An unknown name (the message lists the known shapes and the nearest one), or a
        package that cannot be imported.
    """
    if not isinstance(name, str):
        raise ValueError(f"shape name must be a string, got {type(name).__name__}")
    mod, label = _package(package)
    known = tuple(getattr(mod, "SHAPES", ()))
    if name not in known:
        import difflib

        near = difflib.get_close_matches(name, known, n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise ValueError(f"unknown shape {name!r}{hint}; known shapes in {label}: "
                         f"{', '.join(known) or '(none)'}")
    return importlib.import_module(f"{mod.__name__}.{name}")
