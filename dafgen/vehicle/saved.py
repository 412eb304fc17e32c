"""Save and load a :class:`dafgen.vehicle.vehicle.Vehicle` (.json text or .npz binary).

Both formats keep the matrices (if any) and the modal data exactly (complex arrays as
{"re": [...], "im": [...]}), so a loaded vehicle gives bit-identical forces without
re-solving the eigenproblem. The format tag is "dafgen.Vehicle/1". SI units as in the
Vehicle (kg, N/m, N·s/m, m, N).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["load_vehicle_state", "save_vehicle", "vehicle_state"]


def vehicle_state(self):
    """The dict that :func:`save_vehicle` writes (format "dafgen.Vehicle/1").

    Parameters
    ----------
    self : Vehicle
        The vehicle.

    Returns
    -------
    dict
        JSON-ready state: axle positions, modal data, static load, matrices if any.
    """
    d = dict(
        format="dafgen.Vehicle/1",
        axle_positions=self._l.tolist(),
        repeat_rtol=self._repeat_rtol,
        multiplicity=self._multiplicity.tolist(),
        vector_eigenvalues=_cplx(self._lam_vec),
        G=_cplx(self._G),
        D_contact=_cplx(self._Dvec),
    )
    if self._D2 is not None:
        d["D2_contact"] = _cplx(self._D2)
    if self._static is not None:
        d["static_load"] = self._static.tolist()
    if self._matrices is None:
        d["K_int"] = self._K_int.tolist()
        d["C_int"] = self._C_int.tolist()
    if self._matrices is not None:
        d["max_condition"] = self._max_condition
        d["matrices"] = {k: v.tolist() for k, v in self._matrices.items()}
    return d


def save_vehicle(self, path):
    """Write a vehicle to ``path``: ``.json`` (text) or ``.npz`` (binary).

    Both keep the matrices (if any) and the modal data exactly, so a loaded vehicle gives
    bit-identical forces without re-solving the eigenproblem.

    Parameters
    ----------
    self : Vehicle
        The vehicle.
    path : str or Path
        The file; its suffix chooses the format (ValueError for another).
    """
    path = Path(path)
    state = vehicle_state(self)
    if path.suffix == ".json":
        path.write_text(json.dumps(state, indent=1))
    elif path.suffix == ".npz":
        np.savez(path, state=np.array(json.dumps(state)))
    else:
        raise ValueError(f"unknown vehicle file type {path.suffix!r}: use .json or .npz")


def load_vehicle_state(cls, path):
    """Read a vehicle written by :func:`save_vehicle` (.json or .npz).

    Parameters
    ----------
    cls : type
        :class:`dafgen.Vehicle` (or a subclass).
    path : str or Path
        The file.

    Returns
    -------
    Vehicle
        The vehicle, with the saved matrices and modal data.
    """
    path = Path(path)
    if path.suffix == ".json":
        state = json.loads(path.read_text())
    elif path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as f:
            state = json.loads(str(f["state"]))
    else:
        raise ValueError(f"unknown vehicle file type {path.suffix!r}: use .json or .npz")
    if state.get("format") != "dafgen.Vehicle/1":
        raise ValueError(
            f"{path} is not a dafgen vehicle file (format {state.get('format')!r})")
    obj = cls.__new__(cls)
    obj._l = np.array(state["axle_positions"], dtype=float)
    obj._repeat_rtol = state["repeat_rtol"]
    mats = state.get("matrices")
    if mats is None:
        obj._matrices = None
        obj._K_int = np.array(state["K_int"], float) if "K_int" in state else None
        obj._C_int = np.array(state["C_int"], float) if "C_int" in state else None
        obj._K = obj._C = obj._A = None
        obj._max_condition = np.inf
    else:
        obj._matrices = {k: np.array(v, dtype=float) for k, v in mats.items()}
        mm = obj._matrices
        S = mm["contact"]
        obj._K = mm["K_free"] + S.T @ mm["K_int"] @ S
        obj._C = mm["C_free"] + S.T @ mm["C_int"] @ S
        obj._max_condition = state["max_condition"]
        n = mm["M"].shape[0]
        Minv = np.linalg.inv(mm["M"])
        obj._A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ obj._K, -Minv @ obj._C]])
    obj._phi_state = obj._psi_state = None
    D2 = _uncplx(state["D2_contact"]) if "D2_contact" in state else None
    if D2 is not None and mats is None and obj._K_int is None:
        D2 = None
    obj._set_modal(_uncplx(state["vector_eigenvalues"]), _uncplx(state["G"]),
                   _uncplx(state["D_contact"]), state["multiplicity"], D2=D2)
    sl = state.get("static_load")
    obj._static = None if sl is None else np.array(sl, dtype=float)
    return obj


def _cplx(a):
    a = np.asarray(a, dtype=complex)
    return {"re": a.real.tolist(), "im": a.imag.tolist()}


def _uncplx(d):
    return np.array(d["re"], dtype=float) + 1j * np.array(d["im"], dtype=float)
