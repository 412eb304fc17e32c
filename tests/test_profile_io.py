"""Profile files: CSV and ERD readers and writers (dafgen.road.io)."""

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dafgen.road.profile import Profile

# These tests check the readers on arbitrary values (heights up to 1e3 m, spacings in ft or
# km): the implausible-units warnings they raise are tested in tests/test_road_issue20.py.
pytestmark = pytest.mark.filterwarnings("ignore::dafgen.checks.UnitsWarning")

LTPP_LIKE = """ERDFILEV2.00
      3,      5,     -1,      1,      5,       0.0250,     -1,
TITLE   LTPP-like test section: Run 1
UNITSNAMmm      mm      mm
XUNITS  m
DATE    11/Apr/1997

END
 0.00  1.00  2.00
 0.10  1.10  2.10
-0.20  1.20  2.20
 0.30  1.30  2.30
 0.40  1.40  2.40
"""


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


# ---------------------------------------------------------------- CSV
def test_csv_with_header_units_and_comments(tmp_path):
    f = write(tmp_path, "a.csv", "# made by hand\nx_m, z_mm\n0.0, 0.0\n\n0.5, -12.5\n"
                                 "# a comment in between\n1.0, 3\n")
    p = Profile.read(f)
    assert np.array_equal(p.x, [0.0, 0.5, 1.0])
    assert np.allclose(p.z, [0.0, -0.0125, 0.003], rtol=0, atol=1e-18)
    assert p.name == "a" and p.source == os.fspath(f)


@pytest.mark.parametrize("header, fx, fz", [
    ("x [mm]; z [mm]", 1e-3, 1e-3), ("x(ft)\tz(in)", 0.3048, 0.0254), ("pos,height", 1, 1),
    ("x_cm z_m", 1e-2, 1.0)])
def test_csv_header_unit_forms(tmp_path, header, fx, fz):
    sep = ";" if ";" in header else ("\t" if "\t" in header else ",")
    f = write(tmp_path, "b.csv", f"{header}\n1{sep}2\n3{sep}4\n")
    p = Profile.read(f)
    assert np.allclose(p.x, [fx, 3 * fx]) and np.allclose(p.z, [2 * fz, 4 * fz])


def test_csv_units_argument(tmp_path):
    f = write(tmp_path, "c.csv", "0 0\n1000 -5\n2000 0\n")
    p = Profile.read(f, units="mm")
    assert np.allclose(p.x, [0, 1, 2]) and np.allclose(p.z, [0, -0.005, 0])
    p = Profile.read(f, units=("mm", "m"))
    assert np.allclose(p.z, [0, -5, 0])
    g = write(tmp_path, "d.csv", "x_mm,z_mm\n0,0\n1,1\n")
    assert np.allclose(Profile.read(g, units="mm").x, [0, 1e-3])  # agreeing units are fine
    with pytest.raises(ValueError, match=r"d.csv:1: the file states x in 'mm' but units= says "
                                         r"'m'"):
        Profile.read(g, units="m")


@pytest.mark.parametrize("text, match", [
    ("x,z\n0,0\n1,abc\n", r"bad.csv:3: z 'abc' is not a number"),
    ("x,z\n0,0\n1,2,3\n", r"bad.csv:3: expected 2 columns \(x, z\), found 3"),
    ("0,0\n1,nan\n", r"bad.csv:2: z is 'nan'; every value must be a finite number"),
    ("0,0\n1,1\n1,2\n", r"bad.csv:3: x = 1 repeats x = 1.0 on line 2; positions must be strictly"),
    ("0,0\n2,1\n1,2\n", r"bad.csv:3: x = 1 is smaller than x = 2.0 on line 2"),
    ("x,z\n0,0\n", r"bad.csv: a profile needs at least 2 data lines \(x, z\); found 1"),
    ("", r"bad.csv: a profile needs at least 2 data lines"),
    ("x,y,z\n0,0,0\n", r"bad.csv:1: header 'x,y,z' must name exactly 2 columns"),
    ("x_furlong,z\n0,0\n1,1\n", r"bad.csv:1: x unit 'furlong' is not a known length unit"),
    ("0,0\n1e400,1\n", r"bad.csv:2: x is '1e400'"),
])
def test_csv_malformed(tmp_path, text, match):
    f = write(tmp_path, "bad.csv", text)
    with pytest.raises(ValueError, match=match) as exc:
        Profile.read(f)
    assert "\n" not in str(exc.value)


def test_unreadable_files(tmp_path):
    with pytest.raises(ValueError, match=r"nope.csv: cannot read the profile file"):
        Profile.read(tmp_path / "nope.csv")
    f = tmp_path / "bin.csv"
    f.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ValueError, match=r"bin.csv: not a text file"):
        Profile.read(f)
    with pytest.raises(ValueError, match="units must be"):
        Profile.read(write(tmp_path, "e.csv", "0,0\n1,1\n"), units=3)
    with pytest.raises(ValueError, match="unknown length unit 'parsec'"):
        Profile.read(write(tmp_path, "e.csv", "0,0\n1,1\n"), units="parsec")
    with pytest.raises(ValueError, match="format must be"):
        Profile.read(write(tmp_path, "e.csv", "0,0\n1,1\n"), format="xlsx")


# ---------------------------------------------------------------- ERD
def test_erd_ltpp_like_header(tmp_path):
    f = write(tmp_path, "run1.erd", LTPP_LIKE)
    p = Profile.read(f)
    assert p.name == "LTPP-like test section: Run 1"
    assert np.allclose(p.x, np.arange(5) * 0.025, rtol=0, atol=1e-17)
    assert np.allclose(p.z, [0.0, 1e-4, -2e-4, 3e-4, 4e-4], rtol=0, atol=1e-18)
    p3 = Profile.read(f, channel=3)
    assert np.allclose(p3.z, np.array([2.0, 2.1, 2.2, 2.3, 2.4]) * 1e-3)
    assert p.uniform


def test_erd_wrapped_data_and_feet(tmp_path):
    text = ("ERDFILEV2.00\n 2, 3, -1, 1, 5, 0.5, -1\nUNITSNAMin  in\nXUNITS  ft\nEND\n"
            "1 2 3\n4, 5 6\n")
    p = Profile.read(write(tmp_path, "w.erd", text), channel=2)
    assert np.allclose(p.x, [0, 0.1524, 0.3048]) and np.allclose(p.z, np.array([2, 4, 6]) *
                                                                  0.0254)


@pytest.mark.parametrize("text, match", [
    ("ERDFILEV2.00\n", r"ends after line 1"),
    ("ERDFILEV2.00\n1, 3\nEND\n0\n1\n2\n", r"x.erd:2: ERD line 2 must have at least 6"),
    ("ERDFILEV2.00\n0, 3, -1, 1, 5, 0.1\nEND\n", r"x.erd:2: number of channels \(field 1\)"),
    ("ERDFILEV2.00\n1, 1, -1, 1, 5, 0.1\nEND\n0\n", r"x.erd:2: number of samples \(field 2\)"),
    ("ERDFILEV2.00\n1, 3, -1, 1, 5, -0.1\nEND\n0\n1\n2\n", r"x.erd:2: sample spacing"),
    ("ERDFILEV2.00\n1, 3, -1, 1, 5, 0.1\nTITLE t\n", r"x.erd: ERD header has no END line"),
    ("ERDFILEV2.00\n1, 3, -1, 1, 5, 0.1\nEND\n0\n1\n", r"x.erd: ERD data has 2 values; the "
                                                        r"header \(line 2\) promises 1"),
    ("ERDFILEV2.00\n1, 3, -1, 1, 5, 0.1\nEND\n0\n1\n2\n3\n", r"x.erd:7: more data than"),
    ("ERDFILEV2.00\n1, 3, -1, 1, 5, 0.1\nEND\n0\n1x\n2\n", r"x.erd:5: value '1x' is not a "
                                                           r"number"),
    ("ERDFILEV2.00\n1, 3, -1, 1, 5, 0.1\nUNITSNAMin/mi\nEND\n0\n1\n2\n",
     r"x.erd: channel 1 unit 'in/mi' is not a known length unit"),
])
def test_erd_malformed(tmp_path, text, match):
    f = write(tmp_path, "x.erd", text)
    with pytest.raises(ValueError, match=match) as exc:
        Profile.read(f)
    assert "\n" not in str(exc.value)


def test_erd_channel_and_units_rules(tmp_path):
    f = write(tmp_path, "run1.erd", LTPP_LIKE)
    with pytest.raises(ValueError, match=r"channel must be an integer 1…3"):
        Profile.read(f, channel=4)
    with pytest.raises(ValueError, match="channel= applies to ERD files only"):
        Profile.read(write(tmp_path, "e.csv", "0,0\n1,1\n"), channel=1)
    with pytest.raises(ValueError, match=r"states channel 1 in 'mm' but units= says 'm'"):
        Profile.read(f, units=("m", "m"))
    g = write(tmp_path, "odd.erd", LTPP_LIKE.replace("UNITSNAMmm      mm      mm",
                                                     "UNITSNAMcounts  mm      mm"))
    assert np.allclose(Profile.read(g, units=("m", "mm")).z[1], 1e-4)


# ---------------------------------------------------------------- writers
def test_writers_are_atomic_and_round_trip(tmp_path):
    x = np.arange(7) * 0.025 + 3.0
    z = np.array([0.0, -1e-3, -4.5e-3, -2e-3, 1e-4, 3e-4, 2.5e-4])
    p = Profile.from_samples(x, z)
    f = tmp_path / "p.csv"
    p.write_csv(f, header_lines=["made by test", "second line"])
    text = f.read_text()
    assert text.startswith("# made by test\n# second line\nx_m,z_m\n")
    q = Profile.read(f)
    assert np.array_equal(q.x, p.x) and np.array_equal(q.z, p.z)
    e = tmp_path / "p.erd"
    p.write_erd(e, title="t", units="m")
    r = Profile.read(e)
    assert np.array_equal(r.z, p.z) and np.allclose(r.x, p.x - 3.0, rtol=0, atol=1e-15)
    assert sorted(os.listdir(tmp_path)) == ["p.csv", "p.erd"]  # no temporary files left
    with pytest.raises(ValueError, match="not equally spaced"):
        Profile.from_samples([0, 1, 3], [0, 0, 0]).write_erd(tmp_path / "n.erd")
    assert not (tmp_path / "n.erd").exists()


# ---------------------------------------------------------------- properties
finite = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False, allow_infinity=False)


@st.composite
def samples(draw):
    n = draw(st.integers(2, 40))
    steps = draw(st.lists(st.floats(1e-3, 10.0), min_size=n - 1, max_size=n - 1))
    x0 = draw(st.floats(-100, 100))
    x = x0 + np.concatenate([[0.0], np.cumsum(steps)])
    if np.any(np.diff(x) <= 0):
        x = x0 + np.arange(n) * 0.5
    z = np.array(draw(st.lists(finite, min_size=n, max_size=n)))
    return x, z


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(samples(), st.sampled_from(["m", "mm", "ft"]))
def test_csv_round_trip_property(tmp_path, xz, units):
    x, z = xz
    p = Profile.from_samples(x, z)
    f = tmp_path / "r.csv"
    p.write_csv(f, units=units)
    q = Profile.read(f)
    if units == "m":
        assert np.array_equal(q.x, p.x) and np.array_equal(q.z, p.z)
    else:  # one rounding in each direction of the unit conversion
        assert np.allclose(q.x, p.x, rtol=4e-16, atol=0)
        assert np.allclose(q.z, p.z, rtol=4e-16, atol=0)


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.integers(2, 30), st.floats(1e-3, 1.0), st.lists(finite, min_size=30, max_size=30))
def test_erd_round_trip_property(tmp_path, n, dx, zs):
    z = np.array(zs[:n])
    p = Profile.from_samples(np.arange(n) * dx, z)
    f = tmp_path / "r.erd"
    p.write_erd(f, units="m")
    q = Profile.read(f)
    assert np.array_equal(q.z, p.z)
    assert np.allclose(q.x, p.x, rtol=1e-15, atol=0)


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.one_of(st.binary(max_size=300),
                 st.text(alphabet=st.sampled_from(list("0123456789.,;-+eE \t\nxzmENDRFILV#[]_")),
                         max_size=300).map(lambda s: s.encode()),
                 st.text(max_size=200).map(lambda s: ("ERDFILEV2.00\n" + s).encode())))
def test_garbage_gives_one_line_value_error(tmp_path, data):
    f = tmp_path / "g.dat"
    f.write_bytes(data)
    try:
        p = Profile.read(f)
    except ValueError as exc:
        msg = str(exc)
        assert "\n" not in msg and "g.dat" in msg
    else:  # garbage that happens to be a valid profile must be a consistent one
        assert len(p) >= 2 and np.all(np.diff(p.x) > 0) and np.all(np.isfinite(p.z))


# ---------------------------------------------------------------- the shipped example
def test_example_profile_files_are_reproducible_and_agree():
    import importlib.util

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("make_profile",
                                                  root / "examples" / "make_profile.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    made = mod.make()
    csv = Profile.read(root / "examples" / "profiles" / "pothole_iso_ab.csv")
    erd = Profile.read(root / "examples" / "profiles" / "pothole_iso_ab.erd")
    assert len(csv) == 3001 and np.array_equal(csv.x, made.x) and np.array_equal(csv.z, made.z)
    assert np.allclose(erd.x, csv.x, rtol=0, atol=1e-12)
    assert np.allclose(erd.z, csv.z, rtol=0, atol=1e-12)  # 8 significant digits in mm
    assert csv.uniform and -0.036 < csv.z.min() < -0.034
    assert "SYNTHETIC" in (root / "examples" / "profiles" / "pothole_iso_ab.csv").read_text()[:80]
