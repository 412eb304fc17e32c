"""The tree's promises: the runtime never loads sympy or the generator, and no module
shadows a function the package exports."""

import subprocess
import sys

import numpy as np

import dafgen
from dafgen import models


def _modules_after(code):
    out = subprocess.run([sys.executable, "-c", code + "; import sys; print(sorted(sys.modules))"],
                         capture_output=True, text=True, check=True)
    return set(eval(out.stdout.strip().splitlines()[-1]))   # a list literal of names


def test_forces_need_neither_sympy_nor_codegen():
    loaded = _modules_after(
        "import dafgen.vehicle.vehicle; from dafgen import models; "
        "r = models.half_car().pothole('cosine', 0.01, 0.5, 10.0); r.total_peak")
    assert "dafgen.vehicle.vehicle" in loaded and "generated.cosine" in loaded
    assert "sympy" not in loaded and "mpmath" not in loaded
    assert not any(m.startswith("dafgen.codegen") for m in loaded)


def test_xi_comes_from_the_codegen_wing_lazily():
    loaded = _modules_after("import dafgen")
    assert "sympy" not in loaded
    assert str(dafgen.xi) == "xi" and dafgen.xi.is_real


def test_simulate_is_a_function_every_time():
    veh = models.quarter_car()
    first = dafgen.simulate(veh, "cosine", 0.01, 0.5, 10.0, n_points=5)
    second = dafgen.simulate(veh, "cosine", 0.01, 0.5, 10.0, n_points=5)
    from dafgen import simulate

    assert callable(simulate) and simulate is dafgen.simulate
    third = simulate(veh, "cosine", 0.01, 0.5, 10.0, n_points=5)
    assert np.array_equal(first.force, second.force) and np.array_equal(first.force, third.force)


def test_no_module_shares_a_name_with_an_export():
    import pkgutil

    modules = {m.name for m in pkgutil.iter_modules(dafgen.__path__)}
    assert not modules & {name for name in dafgen.__all__ if name not in ("models",)}, modules
