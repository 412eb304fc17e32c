"""The screening wing: a pothole survey screened against a traffic fleet (needs the
``screen`` extra: pandas, pyarrow, dask, tqdm).

Modules: :mod:`~dafgen.screening.io` (survey files, chunked reading),
:mod:`~dafgen.screening.survey` (survey columns, result columns, the geometric rule),
:mod:`~dafgen.screening.fleet` (fleet files), :mod:`~dafgen.screening.chunk` (one chunk
screened: cases, worst case, damage, rank), :mod:`~dafgen.screening.stream` (the chunked
run, in-process or on Dask), :mod:`~dafgen.screening.result_files` (the output files),
:mod:`~dafgen.screening.run` (:func:`screen`; re-exports the names above),
:mod:`~dafgen.screening.plot` (the screening figure).

Public names load lazily: ``from dafgen.screening import screen, screen_to_files``.
"""

_PUBLIC = {"screen": "dafgen.screening.run", "screen_to_files": "dafgen.screening.run",
           "FleetError": "dafgen.screening.run", "SurveyError": "dafgen.screening.io"}
__all__ = sorted(_PUBLIC)


def __getattr__(name):
    if name in _PUBLIC:
        import importlib

        return getattr(importlib.import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'dafgen.screening' has no attribute {name!r}")
