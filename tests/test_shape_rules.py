"""Every shape rule gives a one-line error naming the file and the rule (issue 2, §1)."""

import subprocess
import sys

import pytest
import sympy

from dafgen.codegen.safe_expr import ShapeError, parse_expression
from dafgen.codegen.shape_file import read_shape
from dafgen.codegen.symbols import xi
from dafgen.codegen.validate import validate


def _write(tmp_path, body, name="bad"):
    path = tmp_path / f"{name}.py"
    path.write_text(body, encoding="utf-8")
    return path


def _error(tmp_path, body, name="bad"):
    path = _write(tmp_path, body, name)
    with pytest.raises(ShapeError) as info:
        src = read_shape(path)
        validate(src.expr, str(path))
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    return message


PLAIN = '"""A test shape."""\n\nfrom dafgen import xi\nfrom sympy import sin, pi, sqrt, Abs\n\n'


@pytest.mark.parametrize("body, rule", [
    (PLAIN + "q = xi * (1 - xi)\n", "r is not defined"),
    (PLAIN + "r = xi * (1 - xi) * y\n", "unknown name 'y'"),
    (PLAIN + "r = sqrt(xi - 1/2) * xi * (1 - xi)\n", "not real on [0, 1]"),
    (PLAIN + "r = Piecewise((xi, xi < 0.5), (1.2 - xi, True))\n", "jumps by"),
    (PLAIN + "r = xi * (1 - xi) / (xi - 1/3)\n", "not finite"),
    (PLAIN + "r = 1 - xi\n", "r(0) must be 0"),
    (PLAIN + "r = 0 * xi\n", "constant"),
    (PLAIN + "r = xi * (1 - xi)\nr = xi\n", "assigned twice"),
    (PLAIN + "import os\nr = xi * (1 - xi)\n", "only 'from dafgen import xi'"),
    (PLAIN + "r = xi.__class__\n", "dunder"),
    (PLAIN + "r = __import__('os').system('echo pwned')\n", "dunder"),
    (PLAIN + "r = sin.func(xi)\n", "attribute access"),
    (PLAIN + "r = open('x')\n", "function 'open' is not allowed"),
    (PLAIN + "r = [xi for xi in (1, 2)]\n", "not allowed"),
    (PLAIN + "r = xi * (1 - xi\n", "syntax error"),
    (PLAIN + "print(1)\nr = xi * (1 - xi)\n", "only imports and assignments"),
    ('from dafgen import xi\nr = xi * (1 - xi)\n', "module docstring"),
])
def test_rule_errors(tmp_path, body, rule):
    assert rule in _error(tmp_path, body)


def test_bad_file_name(tmp_path):
    assert "shape name" in _error(tmp_path, PLAIN + "r = xi*(1-xi)\n", name="Bad-Name")


def test_nothing_runs_from_a_string(tmp_path):
    marker = tmp_path / "pwned"
    text = f"__import__('os').system('touch {marker}')"
    with pytest.raises(ShapeError, match="dunder name '__import__' is not allowed"):
        parse_expression(text, source="cli")
    assert not marker.exists()


def test_normalization_is_reported(tmp_path):
    path = _write(tmp_path, PLAIN + "r = 3 * xi * (1 - xi)\n", "scaled")
    valid = validate(read_shape(path).expr, str(path))
    assert valid.notes and "normalized exactly" in valid.notes[0]
    assert sympy.simplify(valid.expr - 4 * xi * (1 - xi)) == 0


def test_bump_and_two_sided_shapes_are_normalized_peak_to_peak():
    # A dip-and-bump profile: range = max - min, not max.
    valid = validate(sympy.sin(2 * sympy.pi * xi), "<test>")
    assert sympy.simplify(valid.expr - sympy.sin(2 * sympy.pi * xi) / 2) == 0


def test_cli_exit_status_and_one_line_error(tmp_path):
    shapes = tmp_path / "shapes"
    shapes.mkdir()
    _write(shapes, PLAIN + "r = 1 - xi\n", "ramp")
    out = subprocess.run([sys.executable, "-m", "dafgen.cli", "generate", "--shapes",
                          str(shapes), "--out", str(tmp_path / "pkg")],
                         capture_output=True, text=True)
    assert out.returncode == 2
    error_lines = [line for line in out.stderr.splitlines() if line.startswith("error:")]
    assert len(error_lines) == 1 and "ramp.py" in error_lines[0] and "r(0) must be 0" in \
        error_lines[0]
    assert out.stderr.strip() == error_lines[0]       # one line on stderr, no traceback
    assert not (tmp_path / "pkg").exists()


def test_cli_new_refuses_injection_and_writes_valid_shapes(tmp_path):
    from dafgen.cli import main

    shapes = tmp_path / "shapes"
    assert main(["new", "evil", "__import__('os').system('true')", "--shapes",
                 str(shapes)]) == 2
    assert not shapes.exists()
    assert main(["new", "hump", "sin(pi*xi)**2", "--shapes", str(shapes)]) == 0
    src = read_shape(shapes / "hump.py")
    assert sympy.simplify(src.expr - sympy.sin(sympy.pi * xi) ** 2) == 0
