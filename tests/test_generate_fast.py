"""The fast first command (issue 19): content stamps, the quick --check, one-shape
regeneration, the progress lines, the cut gate reference, and the shape-file refusals of
issue 20 (a lambda; (4*xi*(1 - xi))**60 refused in seconds)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import mpmath
import pytest

from dafgen.codegen import build as build_mod
from dafgen.codegen import partial, stamp
from dafgen.codegen.generate import generate, read_manifest
from dafgen.codegen.partial_gate import FastReference, gauss_legendre, partial_gate
from dafgen.codegen.safe_expr import ShapeError, parse_expression
from dafgen.codegen.shape_file import read_shape, read_shape_text
from dafgen.codegen.validate import validate

ROOT = Path(__file__).resolve().parents[1]
NAMES = sorted(p.stem for p in (ROOT / "shapes").glob("*.py") if not p.name.startswith("_"))


def _library_copy(tmp_path):
    """shapes/ and generated/ copied side by side (the same labels, so current stamps)."""
    shutil.copytree(ROOT / "shapes", tmp_path / "shapes")
    shutil.copytree(ROOT / "generated", tmp_path / "generated",
                    ignore=shutil.ignore_patterns("__pycache__", ".dafgen-cache"))
    return tmp_path / "shapes", tmp_path / "generated"


def _snapshot(folder):
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in Path(folder).glob("*.py")}


class _FakeBuild:
    """Stands in for build.build: records the names, returns the committed module with the
    stamp it would now have (so nothing is derived, and the result is a current module)."""

    def __init__(self, changed=False):
        self.names = []
        self.changed = changed

    def __call__(self, source, rel, log=print, gates=True, note=None):
        self.names.append(source.name)
        text = (ROOT / "generated" / f"{source.name}.py").read_text(encoding="utf-8")
        old = stamp.read_stamp(text)
        text = text.replace(old, stamp.stamp_line(source.text, rel), 1)
        if self.changed:
            text += "# changed\n"
        return build_mod.Built(name=source.name, code=text, method="fake, for the test",
                               seconds=0.0)


def test_every_library_module_carries_its_current_stamp():
    manifest = read_manifest(ROOT / "generated")
    for name in NAMES:
        path = ROOT / "generated" / f"{name}.py"
        text = path.read_text(encoding="utf-8")
        head = text.splitlines()[:3]
        assert head[2] == stamp.stamp_line((ROOT / "shapes" / f"{name}.py").read_text(
            encoding="utf-8"), f"shapes/{name}.py"), name
        assert manifest[path.name] == stamp.digest(path.read_bytes()), name


def test_generator_hash_covers_every_stage_and_the_pinned_versions():
    hashed = {p.name for p in stamp.hashed_files()}
    codegen = {p.name for p in (ROOT / "dafgen" / "codegen").glob("*.py")}
    assert codegen - hashed == set(stamp.NOT_HASHED)
    assert {"shape_module.py.j2", "init.py.j2", "build.py", "partial.py",
            "partial_gate.py", "safe_expr.py", "errors.py"} <= hashed
    assert set(stamp.BYTE_VERSIONS) == {"sympy", "mpmath", "numpy", "scipy", "jinja2"}
    constraints = (ROOT / "constraints.txt").read_text()
    assert all(f"{p}==" in constraints for p in stamp.BYTE_VERSIONS)


def test_nothing_changed_derives_nothing_and_writes_nothing(tmp_path, monkeypatch):
    shapes, out = _library_copy(tmp_path)

    def refuse(*args, **kwargs):
        raise AssertionError("a current module was derived again")

    monkeypatch.setattr(build_mod, "build", refuse)
    before = _snapshot(out)
    log = []
    assert generate(shapes, out, log=log.append) == 0
    assert _snapshot(out) == before
    assert log[-1].endswith(f"{len(NAMES)} shapes, 0 file(s) written"), log
    assert f"{len(NAMES)} current" in log[0] and "0 to derive" in log[0]
    assert len(log) == 2
    log.clear()
    assert generate(shapes, out, check=True, log=log.append) == 0
    assert "up to date" in log[-1] and "--check --force" in log[-1]


def test_quick_check_finds_a_hand_edit_a_changed_shape_and_a_changed_generator(
        tmp_path, monkeypatch):
    shapes, out = _library_copy(tmp_path)
    module = out / "poly2.py"
    original = module.read_bytes()
    module.write_bytes(original.replace(b"import numpy as np", b"import numpy as np  # edit"))
    log = []
    assert generate(shapes, out, check=True, log=log.append) == 1
    text = "\n".join(log)
    assert "poly2.py (does not match its manifest digest: hand-edited?)" in text
    module.write_bytes(original)
    shape = shapes / "triangle.py"
    shape.write_text(shape.read_text() + "# a comment\n")
    log.clear()
    assert generate(shapes, out, check=True, log=log.append) == 1
    text = "\n".join(log)
    assert "triangle.py (stale: its stamp differs" in text and "poly2.py" not in text
    shape.write_text((ROOT / "shapes" / "triangle.py").read_text())
    assert generate(shapes, out, check=True, log=lambda m: None) == 0
    monkeypatch.setattr(stamp, "generator_hash", lambda: "0" * 16)
    log.clear()
    assert generate(shapes, out, check=True, log=log.append) == 1
    assert sum("stamp differs" in m for m in log) == len(NAMES)


def test_one_changed_shape_is_derived_alone_then_current(tmp_path, monkeypatch):
    shapes, out = _library_copy(tmp_path)
    fake = _FakeBuild()
    monkeypatch.setattr(build_mod, "build", fake)
    shape = shapes / "sin4.py"
    shape.write_text(shape.read_text() + "# changed\n")
    log = []
    assert generate(shapes, out, log=log.append) == 0
    assert fake.names == ["sin4"]
    assert f"{len(NAMES) - 1} current" in log[0] and "1 to derive with every gate" in log[0]
    assert any(m.startswith("[1/1] sin4: derived and checked in") for m in log)
    assert log[-1].endswith("2 file(s) written")      # the module and __init__ (its digest)
    assert generate(shapes, out, check=True, log=lambda m: None) == 0
    fake.names.clear()
    assert generate(shapes, out, log=lambda m: None) == 0
    assert fake.names == []


def test_force_derives_every_shape_and_check_force_compares_bytes(tmp_path, monkeypatch):
    shapes, out = _library_copy(tmp_path)
    fake = _FakeBuild()
    monkeypatch.setattr(build_mod, "build", fake)
    log = []
    assert generate(shapes, out, force=True, log=log.append) == 0
    assert fake.names == NAMES
    assert len(log) == len(NAMES) + 2       # a head line, one per shape, the summary
    assert log[-1].endswith("0 file(s) written")
    fake.names.clear()
    assert generate(shapes, out, check=True, force=True, log=lambda m: None) == 0
    assert fake.names == NAMES
    monkeypatch.setattr(build_mod, "build", _FakeBuild(changed=True))
    log.clear()
    assert generate(shapes, out, check=True, force=True, log=log.append) == 1
    assert sum("(differs)" in m for m in log) == len(NAMES) + 1     # and __init__.py
    assert generate(shapes, out, check=True, log=lambda m: None) == 0   # nothing written


def test_lambdas_are_refused_as_lambdas(tmp_path):
    for text in ("r = (lambda t: t)(xi)*(1 - xi)", "r = lambda xi: xi*(1 - xi)",
                 "u = lambda: 1\nr = xi*(1 - xi)"):
        path = tmp_path / "lam.py"
        with pytest.raises(ShapeError, match="lambdas are not allowed in a shape") as info:
            read_shape_text(f'"""A lambda."""\n\nfrom dafgen import xi\n\n{text}\n', path)
        assert "attribute" not in str(info.value)
    with pytest.raises(ShapeError, match="lambdas are not allowed"):
        parse_expression("sin(lambda: 1)")
    with pytest.raises(ShapeError, match="attribute access is not allowed"):
        parse_expression("sympy.sin(xi)")


def test_power_60_is_refused_before_its_closed_form(tmp_path, monkeypatch):
    """(4*xi*(1 - xi))**60 took 46 s to be refused; now the partial-DAF panels of a
    polynomial shape come first, and the closed form is never started."""
    def never(*args, **kwargs):
        raise AssertionError("the closed form was started")

    monkeypatch.setattr(build_mod, "closed_form", never)
    shapes = tmp_path / "shapes"
    shapes.mkdir()
    (shapes / "p60.py").write_text('"""Power 60."""\n\nfrom dafgen import xi\n\n'
                                   "r = (4*xi*(1 - xi))**60\n")
    errors = []
    assert generate(shapes, tmp_path / "pkg", log=lambda m: None, error=errors.append) == 2
    assert len(errors) == 1 and "p60.py" in errors[0]
    assert "Taylor series of the shape does not converge on a panel of width 0.125" \
        in errors[0]
    assert not (tmp_path / "pkg").exists()


@pytest.mark.parametrize("n", [7, 40])
@pytest.mark.parametrize("dps", [30, 60, 130])
def test_gauss_legendre_rule_matches_mpmath_and_integrates_exactly(n, dps):
    nodes, weights = gauss_legendre(n, dps)
    with mpmath.workdps(dps):
        ref_nodes, ref_weights = mpmath.mp.gauss_quadrature(n, "legendre")
        order = sorted(range(n), key=lambda i: ref_nodes[i])
        tol = mpmath.mpf(10) ** (-(dps - 3))
        assert nodes == sorted(nodes)
        assert max(abs(x - ref_nodes[i]) for x, i in zip(nodes, order)) < tol
        assert max(abs(w - ref_weights[i]) for w, i in zip(weights, order)) < tol
        exact = mpmath.mpf(2) / (2 * n - 1)          # x**(2n - 2): exact for n nodes
        assert abs(sum(w * x ** (2 * n - 2) for x, w in zip(nodes, weights)) - exact) < tol


def test_fast_reference_gives_the_same_doubles_quick():
    """FastReference against partial.Reference on a few stress pairs of two shapes (the
    whole comparison, with the gates, is the slow test below)."""
    for name, breaks in (("poly2", (0.0, 1.0)), ("triangle", (0.0, 0.5, 1.0))):
        source = read_shape(ROOT / "shapes" / f"{name}.py")
        pieces = list(validate(source.expr, str(source.path)).pieces)
        old = partial.Reference(pieces, (False, False))
        new = FastReference(pieces, (False, False))
        for g, s in partial.check_points(breaks)[3::37]:
            (a, ka), (b, kb) = old(g, s), new(g, s)
            assert a == b, (name, g, s)
            assert kb == pytest.approx(ka, rel=1e-12)


@pytest.mark.slow
def test_fast_reference_and_gate_equal_the_generators_own():
    """FastReference gives the same doubles as partial.Reference, and partial_gate the
    same worst error as partial.self_check (on a subset of the stress pairs, for time)."""
    from dafgen import daf

    for name, step in (("poly2", 12), ("triangle", 40)):
        source = read_shape(ROOT / "shapes" / f"{name}.py")
        valid = validate(source.expr, str(source.path))
        data = partial.prepare(valid, where=str(source.path))
        pairs = partial.check_points(data.breakpoints)[::step]
        singular = (data.head is not None, not data.tail.analytic)
        old = partial.Reference(data.pieces_source, singular)
        new = FastReference(data.pieces_source, singular)
        for g, s in pairs:
            (a, ka), (b, kb) = old(g, s), new(g, s)
            assert a == b, (name, g, s)
            assert kb == pytest.approx(ka, rel=1e-12)
        module = daf(name)
        want = partial.self_check(module, data, pairs=pairs)
        assert partial_gate(module, data, pairs=pairs) == pytest.approx(want, rel=1e-9)
        assert partial_gate(module, data, pairs=pairs, reference=partial.Reference) == want


def _cli(*args, cwd, env=None):
    return subprocess.run([sys.executable, "-m", "dafgen.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True)


def test_help_describes_generate_shapes_and_the_rules(tmp_path):
    out = _cli("generate", "--help", cwd=tmp_path)
    assert out.returncode == 0 and "stamp" in out.stdout and "--check --force" in out.stdout
    out = _cli("shapes", "--help", cwd=tmp_path)
    assert out.returncode == 0 and "installed with dafgen" in out.stdout \
        and "--rules" in out.stdout
    out = _cli("new", "--help", cwd=tmp_path)
    assert "Shape-file rules" in out.stdout and "module docstring" in out.stdout
    rules = _cli("shapes", "--rules", cwd=tmp_path)
    assert rules.returncode == 0
    for needle in ("module docstring", "from dafgen import xi", "from sympy import",
                   "lambda", "Piecewise", "r(0) = 0", "sqrt", "exactly one"):
        assert needle in rules.stdout, needle


def test_new_suggests_the_command_that_works_next(tmp_path):
    out = _cli("new", "bump", "4*xi*(1 - xi)*(1 + xi/2)", "--shapes", "my_shapes",
               cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "dafgen generate --shapes my_shapes --out my_shapes_generated" in out.stdout
    assert "daf('bump', package='./my_shapes_generated')" in out.stdout
    assert (tmp_path / "my_shapes" / "bump.py").is_file()
    bare = _cli("generate", cwd=tmp_path)       # no shapes/ here: a hint, one line
    assert bare.returncode == 2 and bare.stderr.count("\n") == 1
    assert "--shapes DIR --out PACKAGE" in bare.stderr and "needs no generation" in bare.stderr


def _user_folder(tmp_path):
    """A user's project folder holding its own generated/ (one shape, skew_dip), written
    as `dafgen generate` writes a package (module plus manifest __init__)."""
    from dafgen.codegen.generate import render_init, write_package

    text = (ROOT / "generated" / "poly2.py").read_text(encoding="utf-8")
    files = {"skew_dip.py": text}
    files["__init__.py"] = render_init("my_shapes", ["skew_dip"], dict(files))
    write_package(tmp_path / "generated", files, log=lambda m: None)
    return tmp_path


CHECK = """
import dafgen, sys
m = dafgen.daf('cosine')
print('LIB', m.__file__)
print('KNOWN', ','.join(dafgen.known_shapes()))
print('USER', dafgen.daf('skew_dip', package='./generated').__file__)
try:
    dafgen.daf('skew_dip')
except ValueError as exc:
    print('REFUSED', exc)
"""


def test_a_user_generated_folder_never_shadows_the_library(tmp_path):
    user = _user_folder(tmp_path)
    lib = (ROOT / "generated").resolve()
    for code in (CHECK, "import generated\n" + CHECK):     # even imported by name first
        out = subprocess.run([sys.executable, "-c", code], cwd=user, capture_output=True,
                             text=True)
        assert out.returncode == 0, out.stderr
        lines = dict(line.split(" ", 1) for line in out.stdout.splitlines())
        assert Path(lines["LIB"]).resolve() == lib / "cosine.py"
        assert "cosine" in lines["KNOWN"].split(",") and "skew_dip" not in lines["KNOWN"]
        assert Path(lines["USER"]).resolve() == (user / "generated" / "skew_dip.py").resolve()
        assert "unknown shape 'skew_dip'" in lines["REFUSED"]
    listed = _cli("shapes", cwd=user)
    assert listed.returncode == 0 and "cosine:" in listed.stdout and "skew_dip" not in \
        listed.stdout
    own = _cli("shapes", "--out", "generated", cwd=user)
    assert own.returncode == 0 and own.stdout.startswith("skew_dip:")


def test_a_regular_install_finds_its_library_beside_dafgen(tmp_path):
    """The layout a wheel installs (dafgen/ and generated/ side by side in site-packages),
    run from a user folder with its own generated/."""
    site = tmp_path / "site"
    ignore = shutil.ignore_patterns("__pycache__", ".dafgen-cache")
    shutil.copytree(ROOT / "dafgen", site / "dafgen", ignore=ignore)
    shutil.copytree(ROOT / "generated", site / "generated", ignore=ignore)
    user = _user_folder(tmp_path / "user")
    env = dict(os.environ, PYTHONPATH=str(site))
    out = subprocess.run([sys.executable, "-c", CHECK], cwd=user, capture_output=True,
                         text=True, env=env)
    assert out.returncode == 0, out.stderr
    lines = dict(line.split(" ", 1) for line in out.stdout.splitlines())
    assert Path(lines["LIB"]).resolve() == (site / "generated" / "cosine.py").resolve()


@pytest.mark.slow
def test_new_then_the_suggested_command_on_a_fresh_folder(tmp_path):
    """`dafgen new ... --shapes my_shapes`, then the command it prints, in a fresh folder;
    the package it makes is used by path, and the library is untouched by it."""
    out = _cli("new", "bump", "4*xi*(1 - xi)*(1 + xi/2)", "--shapes", "my_shapes",
               cwd=tmp_path)
    command = out.stdout.split("next: `", 1)[1].split("`", 1)[0]
    assert command == "dafgen generate --shapes my_shapes --out my_shapes_generated"
    res = _cli(*command.split()[1:], cwd=tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    assert len(res.stdout.splitlines()) <= 4, res.stdout
    code = ("import dafgen; m = dafgen.daf('bump', package='./my_shapes_generated'); "
            "print(m.phi(1j), dafgen.daf('cosine').__file__)")
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True)
    assert run.returncode == 0, run.stderr
    assert str((ROOT / "generated").resolve()) in run.stdout


@pytest.mark.slow
def test_check_force_regenerates_the_library_byte_for_byte():
    """The full regenerate-and-diff (`dafgen generate --check --force`): every shape
    derived in memory (no gates: a check writes nothing) and compared with the committed
    bytes."""
    out = _cli("generate", "--check", "--force", cwd=ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "every shape derived and compared byte for byte" in out.stdout


def test_shape_gate_evaluator_matches_sympy_substitution():
    """The shape()/slope() gate evaluates the source expression compiled for mpmath; it
    must equal sympy's substitution at 50 digits, across an irrational breakpoint too."""
    import sympy

    from dafgen.codegen import selfcheck
    from dafgen.codegen.symbols import xi

    half = sympy.sqrt(2) / 2
    exprs = [sympy.Piecewise((xi / half, xi < half), ((1 - xi) / (1 - half), True)),
             sympy.exp(xi) * sympy.sin(sympy.pi * xi) * 3 * sympy.sqrt(3) / 2,
             sympy.Abs(sympy.sin(4 * sympy.pi * xi)) * xi]
    for expr in exprs:
        fast = selfcheck._exact_evaluator(expr)
        assert fast.__name__ == "fast", expr
        with mpmath.workdps(50):
            b = mpmath.sqrt(2) / 2
            points = [mpmath.mpf(k) / 37 for k in range(38)] + [b - mpmath.mpf(10) ** -30,
                                                                 b + mpmath.mpf(10) ** -30]
            for x in points:
                want = mpmath.mpf(sympy.N(expr.subs(xi, x), 50))
                assert abs(fast(x) - want) <= mpmath.mpf(10) ** -45 * max(1, abs(want)), \
                    (expr, x)
