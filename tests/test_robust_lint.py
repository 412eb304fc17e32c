"""Generated code is lint-clean for any valid shape (issue 11, defect 2): the package
docstring wraps its list of shapes, long rational constants are printed as correctly
rounded floats, and a generated package of user shapes passes ruff at line length 100."""

import importlib
import shutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy

from dafgen.codegen.generate import generate, render_init
from dafgen.codegen.printer import print_expr
from dafgen.codegen.symbols import xi

ROOT = Path(__file__).resolve().parents[1]
RUFF = shutil.which("ruff")
needs_ruff = pytest.mark.skipif(RUFF is None, reason="ruff is not installed")


def _ruff(path):
    return subprocess.run([RUFF, "check", "--config", str(ROOT / "pyproject.toml"), str(path)],
                          capture_output=True, text=True)


@needs_ruff
def test_init_with_many_long_shape_names_is_lint_clean(tmp_path):
    names = [f"user_shape_number_{k}_with_a_rather_long_descriptive_name" for k in range(40)]
    names.append("x" * 95)          # longer than a line by itself
    modules = {f"{n}.py": f"# module {n}\n" for n in names}
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(render_init("shapes", names, modules))
    for name, text in modules.items():
        (pkg / name).write_text(text)
    out = _ruff(pkg / "__init__.py")
    assert out.returncode == 0, out.stdout
    sys.path.insert(0, str(tmp_path))
    try:
        mod = importlib.import_module("pkg")
        assert list(mod.SHAPES) == names and len(mod.MANIFEST) == len(names)
    finally:
        sys.path.remove(str(tmp_path))
        for key in [k for k in sys.modules if k == "pkg" or k.startswith("pkg.")]:
            del sys.modules[key]


def test_long_rationals_print_as_correctly_rounded_floats():
    q = sympy.Rational(250000000000000000000000000000, 96225044864937627418191463417)
    code = print_expr(q * sympy.sqrt(xi) * (1 - xi))
    assert max(len(tok) for tok in code.replace("*", " ").split()) <= 24, code
    x = np.linspace(0, 1, 101)
    got = eval(code, {"np": np, "x": x})            # the printed code, as numpy runs it
    want = float(Fraction(250000000000000000000000000000, 96225044864937627418191463417))
    assert want == 2.598076211353316                   # 3*sqrt(3)/2 to 30 digits
    assert np.array_equal(got, want * np.sqrt(x) * (1 - x))
    # short rationals stay exact fractions, as in the committed library
    assert print_expr(sympy.Rational(27, 4) * xi) == "(27/4)*x"


LINT_SHAPES = (
    ("sin3", "sin(pi*xi)**3"),
    ("cubic", "27/4*xi*(1 - xi)**2"),
    # algebraic at one end only (fallback route, one-sided end series of phi_partial) and
    # a 30-digit normalization rational
    ("sqrt_end", "sqrt(xi)*(1 - xi)"),
    # complex removable points 1 +- i*pi: the series comments name a complex centre
    ("exp_sin", "exp(xi)*sin(pi*xi)"),
    # an expression longer than a docstring line, and more breakpoints than fit on the
    # BREAKPOINTS line
    ("long_expr", "Min(1, 20*xi, 20*(1 - xi), 5*xi + 1/2, 11/2 - 5*xi, 2*xi + 4/5, "
                  "14/5 - 2*xi, 3*xi + 7/10, 37/10 - 3*xi, 4*xi + 9/17, 77/17 - 4*xi)"),
)


@needs_ruff
@pytest.mark.slow
def test_user_shapes_generate_lint_clean(tmp_path):
    """The issue's examples (sin^3, a 27/4 cubic, sqrt(xi)(1 - xi)) and shapes that hit each
    long-line case of the template (complex series centres, a long expression in the
    docstring, the fallback's end-ray integrands) generate through every gate and pass ruff
    with the project's settings."""
    shapes = tmp_path / "shapes"
    shapes.mkdir()
    for name, expr in LINT_SHAPES:
        (shapes / f"{name}.py").write_text(
            f'"""{name}."""\n\nfrom sympy import Min, exp, pi, sin, sqrt\n\n'
            f"from dafgen import xi\n\nr = {expr}\n")
    assert generate(shapes, tmp_path / "userpkg", log=lambda m: None) == 0
    out = _ruff(tmp_path / "userpkg")
    assert out.returncode == 0, out.stdout
    text = {n: (tmp_path / "userpkg" / f"{n}.py").read_text() for n, _ in LINT_SHAPES}
    # each case really occurs in the generated text
    assert any(f"Series about gamma = (1{sign}3.141592653589793j):" in text["exp_sin"]
               for sign in "+-")
    assert "    r(xi) = " in text["long_expr"] and "\n        " in text["long_expr"].split(
        "r(xi) = ")[1].split("Pothole")[0]
    assert "def _end_rays" in text["sqrt_end"] and "_PP_HEAD_ALPHA = 0.5" in text["sqrt_end"]
    assert "BREAKPOINTS = (\n" in text["long_expr"]
    assert max(len(line) for t in text.values() for line in t.splitlines()) <= 100
    sys.path.insert(0, str(tmp_path))
    try:
        mod = importlib.import_module("userpkg.sqrt_end")
        # Φ(γ, 1) = Φ(γ) and the odd-input rule hold for the generated user shapes too
        g = np.array([-3 + 4j, -0.01j, -200 + 1j])
        assert np.array_equal(mod.phi_partial(g, 1.0), mod.phi(g))
        with pytest.raises(TypeError, match="gamma must be a number"):
            mod.phi("1j")
    finally:
        sys.path.remove(str(tmp_path))
        for key in [k for k in sys.modules if k == "userpkg" or k.startswith("userpkg.")]:
            del sys.modules[key]
