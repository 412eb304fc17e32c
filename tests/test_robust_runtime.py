"""Runtime robustness (issue 11 E, B, 6, 12; issue 10 item 6 hooks): odd inputs to Vehicle get
one-line ValueErrors naming the parameter; absurd speeds are refused; ``dafgen forces
--profile/--road/--footprint/--history`` agree with the Python API and, for --history, with
direct time integration of Eq. (1) (dafgen.simulate, scipy DOP853), not with the code under
test alone."""

import json
from pathlib import Path

import numpy as np
import pytest

import dafgen
from dafgen import models
from dafgen.cli import main
from dafgen.road.profile import Profile
from dafgen.road.road import Road
from dafgen.vehicle.simulation import simulate
from dafgen.vehicle.vehicle import Vehicle

ROOT = Path(__file__).resolve().parents[1]
PROFILE = ROOT / "examples" / "profiles" / "pothole_iso_ab.csv"
ROAD = ROOT / "examples" / "road_three_features.toml"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def _sdof(**kw):
    a = dict(M=[[1.0]], K=[[0.0]], C=[[0.0]], contact=[[1.0]], K_int=[[1e3]], C_int=[[10.0]],
             axle_positions=[0.0])
    a.update(kw)
    return Vehicle(**a)


def _two_dof(**kw):
    a = dict(M=np.diag([400.0, 40.0]), K=2e4 * np.array([[1.0, -1.0], [-1.0, 1.0]]),
             C=1500.0 * np.array([[1.0, -1.0], [-1.0, 1.0]]), contact=[[0.0, 1.0]],
             K_int=[[2e5]], C_int=[[0.0]], axle_positions=[0.0])
    a.update(kw)
    return Vehicle(**a)


# ---------------------------------------------------------------------- E: odd inputs
@pytest.mark.parametrize("kw, match", [
    (dict(M=np.array([[1.0 + 1e-3j]])), r"^M must be real; it has non-zero imaginary"),
    (dict(K_int=np.array([[1e3 + 5j]])), r"^K_int must be real"),
    (dict(M=[[True]]), r"^M must be numbers, not booleans"),
    (dict(M=np.array([[True]])), r"^M must be numbers, not booleans"),
    (dict(M=[["5"]]), r"^M must be numbers, not strings"),
    (dict(C_int="10"), r"^C_int must be numbers, not strings"),
    (dict(M=[[0.0]]), r"^M must be symmetric positive definite .* all zeros"),
    (dict(M=0.0), r"^M must be 2-dimensional; got shape \(\)"),
    (dict(M=np.zeros((0, 0))), r"^M must be at least 1 × 1 \(one DOF\); got shape \(0, 0\)"),
    (dict(M=None), r"^M is missing \(None\)"),
    (dict(M=[[1.0, None]]), r"^M contains None"),
    (dict(M=np.ma.masked_array([[1.0]], mask=[[True]])), r"^M has masked entries"),
    (dict(axle_positions=[np.float64(5.0)]), r"got l_1 = 5\.0 m$"),
])
def test_odd_inputs_to_vehicle(kw, match):
    with pytest.raises(ValueError, match=match) as exc:
        _sdof(**kw)
    assert "\n" not in str(exc.value) and "np.float64" not in str(exc.value)


@pytest.mark.parametrize("name", ["K", "C"])
def test_non_symmetric_stiffness_or_damping(name):
    good = _two_dof()
    X = (good.matrices["K_free"] if name == "K" else good.matrices["C_free"]).copy()
    X[0, 1] *= 1.001  # 0.1 % asymmetry: a non-reciprocal element, not rounding
    with pytest.raises(ValueError, match=rf"^{name} must be symmetric .*{name}\[0, 1\]"):
        _two_dof(**{name: X})
    X = (good.matrices["K_free"] if name == "K" else good.matrices["C_free"]).copy()
    X[0, 1] *= 1 + 1e-14  # rounding-level asymmetry is accepted (rule: 1e-12·max|X|)
    _two_dof(**{name: X})


def test_complex_with_zero_imaginary_part_is_read_as_real():
    a = _two_dof(M=np.diag([400.0, 40.0]).astype(complex))
    b = _two_dof()
    np.testing.assert_array_equal(a.eigenvalues, b.eigenvalues)


@pytest.mark.parametrize("kw, match", [
    (dict(depth=None), r"^depth is missing \(None\)"),
    (dict(depth="0.01"), r"^depth must be numbers, not strings"),
    (dict(width=True), r"^width must be numbers, not booleans"),
    (dict(speed=np.float64(-5.0)), r"^speed must be > 0 \(got min -5\.0\)"),
    (dict(depth=0.01 + 0.01j), r"^depth must be real"),
])
def test_odd_inputs_to_pothole(kw, match):
    a = dict(shape="cosine", depth=0.01, width=0.5, speed=10.0)
    a.update(kw)
    with pytest.raises(ValueError, match=match):
        models.quarter_car().pothole(**a)


@pytest.mark.parametrize("func, kw, match", [
    (models.quarter_car, dict(k1=-2e6), r"^k1 must be a finite stiffness > 0 N/m; got -2000000"),
    (models.quarter_car, dict(c2=-1.0), r"^c2 must be a finite damping ≥ 0 N·s/m"),
    (models.half_car, dict(m_axle=(900.0, -1.0)), r"^m_axle must be a finite mass > 0 kg"),
    (models.half_car, dict(k_t=(1e6,)), r"^k_t must be two values"),
    (models.sdof, dict(f0=np.float64(-1.0), zeta=0.1, k=1e5), r"got -1\.0$"),
    (models.golden_car, dict(m_s=0.0), r"^m_s must be a finite mass > 0 kg"),
])
def test_model_parameters_named(func, kw, match):
    with pytest.raises(ValueError, match=match):
        func(**kw)


# ---------------------------------------------------------------------- B: absurd speeds
@pytest.mark.parametrize("speed, match", [
    (5e-324, "passage time T_p"), (1e-300, "passage time T_p"),
])
def test_tiny_speed_refused_by_api(speed, match):
    with pytest.raises(ValueError, match=match):
        models.half_car().pothole("cosine", 0.01, 0.5, speed)


def test_slow_whole_event_refused_before_allocating():
    res = models.half_car().pothole("cosine", 0.01, 0.5, 1e-5)  # harmonics are fine
    assert np.all(np.isfinite(res.amplitude))
    with pytest.raises(ValueError, match="MAX_EVENT_SAMPLES"):
        _ = res.event_peak


@pytest.mark.parametrize("speed", ["5e-324", "1e-11"])
def test_tiny_speed_cli_exit_2(capsys, speed):
    code, out, err = run(capsys, "forces", "--vehicle", "half-car", "--depth", "0.01",
                         "--width", "0.5", "--speed", speed)
    assert code == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1 and "speed" in err


# ---------------------------------------------------------------------- 6, 12: messages
def test_unknown_shape_suggests_nearest():
    with pytest.raises(ValueError, match=r"unknown shape 'cosin' \(did you mean 'cosine'\?\)"):
        dafgen.daf("cosin")


def test_unknown_shape_cli_points_at_package(capsys, tmp_path, monkeypatch):
    pkg = tmp_path / "mylib"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("SHAPES = ('bowl',)\n")
    (pkg / "bowl.py").write_text("")
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "forces", "--shape", "bowl", "--depth", "0.01", "--width",
                         "0.5", "--speed", "10")
    assert code == 2 and "pass --package mylib" in err and err.count("\n") == 1


def test_toml_family_names_the_key(capsys, tmp_path):
    f = tmp_path / "neg.toml"
    f.write_text('family = "quarter-car"\nk1 = -2e6\n')
    code, out, err = run(capsys, "forces", "--vehicle", f, "--depth", "0.01", "--width", "0.5",
                         "--speed", "10")
    assert code == 2
    assert err == f"error: {f}: key 'k1': must be a finite stiffness > 0 N/m; got -2000000.0\n"


# ---------------------------------------------------------------------- issue 10 hooks
def test_vehicle_traverse_is_road_traverse():
    hc = models.half_car()
    prof = Profile.read(PROFILE)
    a = hc.traverse(prof, [10.0, 20.0], footprint=0.25)
    b = dafgen.traverse(hc, prof, [10.0, 20.0], footprint=0.25)
    np.testing.assert_array_equal(a.event_peak, b.event_peak)
    assert a.event_peak.shape == (2, 2)


@pytest.mark.parametrize("source, footprint", [
    (("--profile", PROFILE), None), (("--profile", PROFILE), "0.25"),
    (("--road", ROAD), None),
])
def test_forces_profile_and_road_match_the_api(capsys, source, footprint):
    argv = ["forces", "--vehicle", "half-car", *source, "--speed", "15", "--json"]
    if footprint:
        argv += ["--footprint", footprint]
    code, out, err = run(capsys, *argv)
    assert code == 0, err
    d = json.loads(out)
    road = Profile.read(PROFILE) if source[0] == "--profile" else Road.read(ROAD)
    res = models.half_car().traverse(road, 15.0,
                                     footprint=None if footprint is None else float(footprint))
    assert d["passage_time_s"] == float(res.passage_time)
    for i, c in enumerate(d["contacts"]):
        assert c["event_peak_n"] == float(res.event_peak[i])
        assert c["event_peak_time_s"] == float(res.event_peak_time[i])
        assert c["after_peak_n"] == float(res.total_peak[i])
        assert c["max_load_n"] == float(res.max_load[i])
        assert [h["amplitude_n"] for h in c["harmonics"]] == res.amplitude[i].tolist()
    assert "road position 0" in d["conventions"]["time"]


def test_forces_road_footprint_with_library_shapes(capsys):
    """A footprint over a road of library shapes (issue 10 item 4, dafgen.road.footprint): the
    CLI gives the same event peaks as the API, and a 0.25 m footprint lowers them."""
    from dafgen.road.road import Road, traverse

    code, out, err = run(capsys, "forces", "--vehicle", "half-car", "--road", ROAD, "--speed",
                         "15", "--footprint", "0.25", "--json")
    assert code == 0, err
    d = json.loads(out)
    road = Road.read(ROAD)
    hc = models.half_car()
    with_fp = traverse(hc, road, 15.0, footprint=0.25)
    point = traverse(hc, road, 15.0)
    got = [c["event_peak_n"] for c in d["contacts"]]
    assert np.allclose(got, np.asarray(with_fp.event_peak).ravel(), rtol=1e-12, atol=0)
    assert np.all(np.asarray(with_fp.event_peak) < np.asarray(point.event_peak))


def test_forces_library_pothole_with_footprint(capsys):
    """`dafgen forces --shape ... --footprint L`: the one-feature road of that pothole with
    the tire footprint, the same event peak and loads as vehicle.pothole(..., footprint=L)."""
    code, out, err = run(capsys, "forces", "--vehicle", "quarter-car", "--shape", "cosine",
                         "--depth", "0.02", "--width", "0.1", "--speed", "20",
                         "--footprint", "0.25", "--json")
    assert code == 0, err
    c = json.loads(out)["contacts"][0]
    r = models.quarter_car().pothole("cosine", 0.02, 0.1, 20.0, footprint=0.25)
    assert np.isclose(c["event_peak_n"], float(np.ravel(r.event_peak)[0]), rtol=1e-12, atol=0)
    assert np.isclose(c["max_load_n"], float(np.ravel(r.max_load)[0]), rtol=1e-12, atol=0)
    point = models.quarter_car().pothole("cosine", 0.02, 0.1, 20.0)
    assert c["event_peak_n"] < 0.5 * float(np.ravel(point.event_peak)[0])


def test_forces_profile_units(capsys, tmp_path):
    prof = Profile.read(PROFILE)
    mm = tmp_path / "p_mm.csv"
    mm.write_text("".join(f"{x * 1e3:.17g} {z * 1e3:.17g}\n" for x, z in zip(prof.x, prof.z)))
    c1 = json.loads(run(capsys, "forces", "--vehicle", "half-car", "--profile", PROFILE,
                        "--speed", "15", "--json")[1])
    code, out, err = run(capsys, "forces", "--vehicle", "half-car", "--profile", mm,
                         "--units", "mm", "--speed", "15", "--json")
    assert code == 0, err
    c2 = json.loads(out)
    for a, b in zip(c1["contacts"], c2["contacts"]):
        assert b["event_peak_n"] == pytest.approx(a["event_peak_n"], rel=1e-12)


@pytest.mark.parametrize("extra, needle", [
    (("--profile", PROFILE, "--depth", "0.01"), "--depth describes a library pothole"),
    (("--profile", PROFILE, "--footprint", "0"), "must be a finite number > 0"),
    (("--road", ROAD, "--units", "mm"), "--units applies to --profile only"),
    (("--depth", "0.01", "--width", "0.5", "--units", "mm"), "--units applies only"),
    (("--width", "0.5", "--footprint", "0.2"), "needs --depth and --width"),
    (("--depth", "0.01",), "needs --depth and --width"),
    (("--profile", "missing.csv"), "missing.csv"),
])
def test_forces_road_bad_input(capsys, extra, needle):
    try:
        code, out, err = run(capsys, "forces", "--vehicle", "half-car", "--speed", "15", *extra)
    except SystemExit as exc:  # argparse's own checks
        code, err = exc.code, capsys.readouterr().err
    assert code == 2 and needle in err


def test_history_against_time_integration(capsys, tmp_path):
    """--history F(t) of a library pothole vs direct integration of Eq. (1) at the same t."""
    h = tmp_path / "hist.csv"
    code, out, err = run(capsys, "forces", "--vehicle", "quarter-car", "--depth", "0.01",
                         "--width", "0.5", "--speed", "10", "--history", h,
                         "--history-points", "3001")
    assert code == 0, err
    lines = h.read_text().splitlines()
    head = [ln for ln in lines if ln.startswith("#")]
    assert any("time origin: t = 0 when the first contact enters the pothole" in ln
               for ln in head)
    assert any("positive when the tire UNLOADS" in ln for ln in head)
    data = np.loadtxt(h, delimiter=",", comments="#", skiprows=len(head) + 1)
    t, F, load = data[:, 0], data[:, 1], data[:, 2]
    sim = simulate(models.quarter_car(), "cosine", 0.01, 0.5, 10.0, t_after=0.1,
                   t_event=t)
    scale = np.max(np.abs(sim.event_force))
    err = np.max(np.abs(F - sim.event_force[:, 0])) / scale
    assert err < 1e-8, err
    W = (3.6e4 + 2 * 2e3) * 9.80665  # quarter-car weight on its axle [N]
    np.testing.assert_allclose(load, W - F, rtol=1e-11)


def test_history_of_a_profile_matches_force(capsys, tmp_path):
    h = tmp_path / "hist.csv"
    code, out, err = run(capsys, "forces", "--vehicle", "half-car", "--profile", PROFILE,
                         "--speed", "15", "--history", h, "--history-points", "501")
    assert code == 0, err
    data = np.loadtxt(h, delimiter=",", comments="#", skiprows=5)
    res = models.half_car().traverse(Profile.read(PROFILE), 15.0)
    np.testing.assert_allclose(data[:, 1:3], res.force(data[:, 0]), rtol=1e-11,
                               atol=1e-9 * np.max(np.abs(data[:, 1:3])))
    assert not list(tmp_path.glob("*.tmp"))


def test_history_bad_folder_writes_nothing(capsys, tmp_path):
    code, out, err = run(capsys, "forces", "--depth", "0.01", "--width", "0.5", "--speed",
                         "10", "--history", tmp_path / "no" / "h.csv")
    assert code == 2 and "does not exist" in err and out == ""


# ---------------------------------------------------------------------- 4, 5: dafgen map
MAP = ("map", "--widths", "0.2:1:4", "--speeds", "5:20:3")


@pytest.mark.parametrize("out, needle", [
    ("nodir/m.png", "does not exist"), ("m_noext", "no file extension"),
    ("m.xyz", "unknown figure format 'xyz'"),
])
def test_map_out_checked_before_computing(capsys, tmp_path, monkeypatch, out, needle):
    from dafgen.cli import map_command

    def boom(*a, **k):  # the grid must not be computed for a bad --out
        raise AssertionError("computed before checking --out")

    # both grid routes (the default event peak and the after-passage quantities)
    monkeypatch.setattr(map_command, "map_forces", boom)
    monkeypatch.setattr(map_command, "map_event", boom)
    code, o, err = run(capsys, *MAP, "--out", tmp_path / out)
    assert code == 2 and needle in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("ext, magic", [("jpg", b"\xff\xd8"), ("pdf", b"%PDF"),
                                        ("svg", b"<?xml")])
def test_map_other_formats_written_where_said(capsys, tmp_path, ext, magic):
    out = tmp_path / f"m.{ext}"
    code, o, err = run(capsys, *MAP, "--out", out)
    assert code == 0, err
    assert o.startswith(f"wrote {out}") and out.read_bytes().startswith(magic)
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]


def test_map_huge_grid_refused_with_what_fits(capsys):
    code, o, err = run(capsys, "map", "--widths", "0.2:1:300000", "--speeds", "5:20:300000")
    assert code == 2 and "the largest grid that fits is about" in err and o == ""


def test_map_csv_long_form_matches_api(capsys, tmp_path):
    csv = tmp_path / "m.csv"
    # (the per-mode long form is --quantity harmonics; the default is now event-peak)
    code, o, err = run(capsys, *MAP, "--quantity", "harmonics", "--out", tmp_path / "m.png",
                       "--csv", csv)
    assert code == 0, err
    rows = [ln.split(",") for ln in csv.read_text().splitlines() if not ln.startswith("#")]
    assert rows[0] == ["speed_m_s", "width_m", "contact", "mode", "amplitude_n",
                       "peak_after_t_p_n"]
    qc = models.quarter_car()
    body = rows[1:]
    assert len(body) == 3 * 4 * (2 + 1)
    for r in body:
        res = qc.pothole("cosine", 0.01, float(r[1]), float(r[0]))
        if r[3] == "sum":
            assert float(r[5]) == pytest.approx(float(res.total_peak[0]), rel=1e-12)
        else:
            j = int(r[3]) - 1
            assert float(r[4]) == pytest.approx(float(res.amplitude[0, j]), rel=1e-12)
            assert float(r[5]) == pytest.approx(float(res.peak[0, j]), rel=1e-12)


def test_map_event_csv(capsys, tmp_path):
    csv = tmp_path / "e.csv"
    code, o, err = run(capsys, *MAP, "--quantity", "event-peak", "--out", tmp_path / "e.png",
                       "--csv", csv)
    assert code == 0, err
    rows = [ln.split(",") for ln in csv.read_text().splitlines() if not ln.startswith("#")]
    assert rows[0] == ["speed_m_s", "width_m", "contact", "event_peak_n", "lift_off"]
    r = rows[5]
    res = models.quarter_car().pothole("cosine", 0.01, float(r[1]), float(r[0]))
    assert float(r[3]) == pytest.approx(float(res.event_peak[0]), rel=1e-12)
    assert r[4] == str(bool(res.lift_off[0])).lower()


def test_progress_warns_for_long_runs():
    import io

    from dafgen.cli.vehicle_commands import _Progress

    buf = io.StringIO()
    bar = _Progress(1000, "map", stream=buf)
    bar._t0 -= 1.0  # the first chunk took at least 1 s: 1000 chunks ≈ 1000 s
    bar.step()
    assert buf.getvalue().startswith("note: map will take about")


# ---------------------------------------------------------------------- 8, 9: units, maxima
def test_golden_car_forces_are_per_kg(capsys):
    code, out, err = run(capsys, "forces", "--vehicle", "golden-car", "--depth", "0.02",
                         "--width", "0.5", "--speed", "10", "--json")
    d = json.loads(out)
    assert "per kg of sprung mass" in d["vehicle"]
    # forces scale with m_s (all of M, K, C, K_int do): m_s = 1000 kg gives 1000 × the N
    big = models.golden_car(m_s=1000.0).pothole("cosine", 0.02, 0.5, 10.0)
    assert float(big.event_peak[0]) == pytest.approx(1000 * d["contacts"][0]["event_peak_n"],
                                                     rel=1e-9)


def test_verify_says_which_maximum(capsys):
    code, out, err = run(capsys, "verify", "--vehicle", "quarter-car", "--depth", "0.01",
                         "--width", "0.5", "--speed", "10")
    assert code == 0
    assert "largest |F| over the 8001 simulated samples" in out
    assert "(analytic supremum)" in out


# ---------------------------------------------------------------------- dafgen vehicles
def test_vehicles_lists_builtins(capsys):
    code, out, err = run(capsys, "vehicles")
    assert code == 0
    for name in ("quarter-car", "half-car", "sdof", "golden-car"):
        assert name in out
    assert "2.05, 13.3 Hz" in out  # the paper's quarter-car (Section 7.2): 2.05 and 13.3 Hz


@pytest.mark.parametrize("name", ["quarter-car", "half-car", "sdof", "golden-car",
                                  str(ROOT / "examples" / "fleet" / "artic_5axle.toml")])
def test_vehicles_toml_round_trip(capsys, tmp_path, name):
    from dafgen.vehicle.files import load_vehicle

    out_toml = tmp_path / "v.toml"
    code, out, err = run(capsys, "vehicles", name, "--toml", out_toml)
    assert code == 0, err
    assert "freq [Hz]" in out and "static load [N]" in out
    a, _ = load_vehicle(name)
    b, _ = load_vehicle(out_toml)
    for k, v in a.matrices.items():
        np.testing.assert_array_equal(b.matrices[k], v)
    np.testing.assert_array_equal(b.axle_positions, a.axle_positions)
    np.testing.assert_array_equal(b.static_load, a.static_load)
    np.testing.assert_allclose(b.eigenvalues, a.eigenvalues, rtol=1e-12)


def test_vehicles_family_parameters_are_toml(capsys, tmp_path):
    code, out, err = run(capsys, "vehicles", "half-car")
    params = out.split("takes these keys)\n")[1].split("M [kg]")[0]
    f = tmp_path / "fam.toml"
    f.write_text('family = "half-car"\n' + "\n".join(ln.strip() for ln in params.splitlines()))
    code, out2, err = run(capsys, "vehicles", f)
    assert code == 0, err
    assert out2.split("axle_positions")[1] == out.split("axle_positions")[1]


@pytest.mark.parametrize("argv, needle", [
    (("vehicles", "lorry"), "unknown vehicle 'lorry'"),
    (("vehicles", "half-car", "--toml", "/nonexistent/x.toml"), "does not exist"),
    (("vehicles", "--toml", "x.toml"), "needs a vehicle NAME"),
])
def test_vehicles_bad_input(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and needle in err and err.count("\n") == 1


# ---------------------------------------------------------------------- README "Real trucks"
def test_three_axle_example_runs_and_verifies(capsys):
    """examples/truck_3axle_tandem.toml: dafgen forces runs it; dafgen verify (direct time
    integration) agrees; static loads add up to the total weight (independent: Σm·g)."""
    from dafgen.vehicle.files import load_vehicle

    truck = ROOT / "examples" / "truck_3axle_tandem.toml"
    v, _ = load_vehicle(truck)
    total_mass = 23000.0 + 700.0 + 1000.0 + 1000.0
    assert v.static_load.sum() == pytest.approx(total_mass * 9.80665, rel=1e-12)
    assert v.n_contacts == 3 and v.axle_positions.tolist() == [0.0, 5.0, 6.3]
    case = ("--vehicle", truck, "--depth", "0.02", "--width", "0.6", "--speed", "15")
    code, out, err = run(capsys, "forces", *case)
    assert code == 0 and "3 contact point(s), 5 mode(s)" in out
    code, out, err = run(capsys, "verify", *case)
    assert code == 0, out
    rel = float(out.split("relative disagreement ")[1].split()[0])
    assert rel < 1e-9


# ---------------------------------------------------------------------- 10: undamped
def test_undamped_sdof_against_time_integration():
    """ζ = 0: marginally stable, accepted; after-T_p and whole-event force vs DOP853; the
    one-mode peak is the amplitude (Remark 1), attained."""
    v = models.sdof(2.0, 0.0, 1e5)
    assert v.eigenvalues.real.tolist() == [0.0] and v.damping_ratio.tolist() == [0.0]
    r = v.pothole("cosine", 0.01, 0.5, 10.0)
    sim = simulate(v, "cosine", 0.01, 0.5, 10.0, t_after=3.0, n_points=3001)
    scale = np.max(np.abs(sim.force))
    assert np.max(np.abs(r.contact_force(sim.t) - sim.force)) / scale < 1e-9
    assert np.max(np.abs(r.force(sim.event_t) - sim.event_force)) / scale < 1e-9
    assert float(r.total_peak[0]) == pytest.approx(float(r.amplitude[0, 0]), rel=1e-15)
    assert float(r.total_peak[0]) == pytest.approx(scale, rel=1e-5)  # the samples reach it
    assert np.isfinite(r.total_peak_time[0])


@pytest.mark.slow
def test_undamped_quarter_car_sum_bound():
    """c1 = c2 = 0: two undamped modes; force(t) vs DOP853 over 20 s; total_peak is the sum
    bound Σ amplitudes (time inf), never below a simulated sample and approached by them."""
    qc = models.quarter_car(c1=0.0, c2=0.0)
    r = qc.pothole("cosine", 0.01, 0.5, 10.0)
    sim = simulate(qc, "cosine", 0.01, 0.5, 10.0, t_after=20.0, n_points=200001)
    scale = np.max(np.abs(sim.force))
    assert np.max(np.abs(r.contact_force(sim.t) - sim.force)) / scale < 1e-8
    bound = float(np.sum(r.amplitude))
    assert float(r.total_peak[0]) == bound and np.isinf(r.total_peak_time[0])
    assert scale <= bound and scale > 0.999 * bound
    # the whole-event engine forms the same amplitudes by its own route (a·Φ·G·D in another
    # order): the same sum bound to rounding
    assert abs(float(r.event_peak[0]) - bound) <= 4 * np.finfo(float).eps * bound


def test_undamped_several_contacts_whole_event_against_time_integration():
    """Issue 11 item 10: an undamped half-car's whole-event peaks exist (they used to be
    refused). The passage peak is attained, so it matches dense sampling of an independent
    DOP853 integration of Eq. (1) over the passage; the event peak (a sup over t ≥ 0 of a
    sum that never decays) is at least every sampled |F|."""
    from dafgen.vehicle.simulation import simulate

    hc = models.half_car(c_s=(0.0, 0.0))
    r = hc.pothole("cosine", 0.01, 0.5, 10.0)
    assert np.all(np.isfinite(r.amplitude))
    T_p = float(np.asarray(r.passage_time).reshape(-1)[0])
    sim = simulate(hc, "cosine", 0.01, 0.5, 10.0, t_after=1.0,
                   t_event=np.r_[np.linspace(0.0, T_p, 100001), T_p + np.linspace(0, 1, 20001)[1:]])
    on = sim.event_t <= T_p
    sampled = np.max(np.abs(sim.event_force[on]), axis=0)  # step 1e-6 s: error ~1e-9
    passage = np.asarray(r.passage_peak).reshape(-1)
    assert np.all(np.abs(passage - sampled) <= 1e-6 * sampled), (passage, sampled)
    peak = np.asarray(r.event_peak).reshape(-1)
    assert np.all(np.isfinite(peak))
    assert np.all(peak >= np.max(np.abs(sim.event_force), axis=0) * (1 - 1e-9))


@pytest.mark.slow
def test_undamped_cli_table_and_json(capsys, tmp_path):
    f = tmp_path / "und.toml"
    f.write_text('family = "quarter-car"\nc1 = 0.0\nc2 = 0.0\n')
    case = ("--vehicle", f, "--depth", "0.01", "--width", "0.5", "--speed", "10")
    code, out, err = run(capsys, "forces", *case)
    assert code == 0 and "sum bound of undamped harmonics" in out
    code, out, err = run(capsys, "forces", *case, "--json")
    c = json.loads(out)["contacts"][0]
    assert c["after_peak_time_after_t_p_s"] is None and "Infinity" not in out
    code, out, err = run(capsys, "verify", *case)
    assert code == 0, out


def test_width_below_a_micrometre_is_refused():
    """A property test of the screening found b = 1e-236 m giving NaN fractions s in the
    whole-event engine; such widths are refused with the rule."""
    import pytest

    from dafgen import models

    qc = models.quarter_car()
    with pytest.raises(ValueError, match=r"width must be ≥ 1e-06 m"):
        qc.pothole("cosine", 0.01, 9.9e-237, 10.0)
    assert qc.pothole("cosine", 0.01, 1e-6, 10.0).event_peak[0] > 0
