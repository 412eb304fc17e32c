"""The screening's outputs never overwrite its inputs, never leave debris and never leave an
inconsistent output set (issue 20), with the issue's reproducers; a real ``kill -9``."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from dafgen.outputs import OutputError
from dafgen.screening.run import screen_to_files

ROOT = Path(__file__).resolve().parents[1]
FLEET = ROOT / "examples" / "fleet" / "fleet.toml"
SURVEY = ROOT / "examples" / "survey" / "survey.csv"

SURVEY_TEXT = """\
# comments and the raw text of the cells must survive
id,depth_mm,width_mm,shape,speed_limit_kmh,lon,lat
A,12,400,cosine,50,10.1,63.1
B,25,300,half_sine,80,10.2,63.2
"""
NO_GEO = "id,depth_mm,width_mm,shape,speed_limit_kmh\nA,12,400,cosine,50\n"
FLEET_TEXT = """\
[[vehicle]]
name = "truck"
model = "truck.toml"
share = 1.0
speeds = [15.0]
"""


@pytest.fixture
def work(tmp_path):
    (tmp_path / "inp.csv").write_text(SURVEY_TEXT)
    shutil.copy(ROOT / "examples" / "fleet" / "truck_2axle.toml", tmp_path / "truck.toml")
    (tmp_path / "f.toml").write_text(FLEET_TEXT)
    return tmp_path


DAFGEN = [sys.executable, "-c", "import sys; from dafgen.cli import main; sys.exit(main())"]
"""The ``dafgen`` command as a subprocess (the console script's own entry point)."""


def _cli(*args, cwd):
    return subprocess.run([*DAFGEN, *map(str, args), "--no-progress"],
                          capture_output=True, text=True, cwd=cwd, timeout=300)


def _snapshot(folder):
    return {p.name: p.read_bytes() for p in sorted(Path(folder).iterdir()) if p.is_file()}


def _temps(folder):
    return sorted(p.name for p in Path(folder).iterdir() if p.name.endswith(".tmp"))


@pytest.mark.parametrize("extra,label", [
    (["--out", "inp.parquet", "--csv"], "the CSV copy"),           # the reproducer
    (["--out", "r.parquet", "--cases", "inp.parquet", "--csv"], "the per-case CSV copy"),
    (["--out", "r.parquet", "--figure", "f.toml"], "the figure"),
    (["--out", "r.parquet", "--geojson", "truck.toml"], "the GeoJSON file"),
])
def test_an_output_that_is_an_input_is_refused_and_nothing_written(work, extra, label):
    before = _snapshot(work)
    p = _cli("screen", "inp.csv", "--fleet", "f.toml", *extra, cwd=work)
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
    assert label in p.stderr and "never overwrites an input" in p.stderr
    assert _snapshot(work) == before and not _temps(work)


def test_a_parquet_survey_given_as_its_own_out_is_refused(work):
    pd.read_csv(work / "inp.csv", comment="#").to_parquet(work / "s.parquet")
    before = _snapshot(work)
    p = _cli("screen", "s.parquet", "--fleet", "f.toml", "--out", "s.parquet", cwd=work)
    assert p.returncode == 2 and "--out s.parquet is the survey" in p.stderr
    assert _snapshot(work) == before


def test_the_output_through_a_symlink_or_dotdot_is_still_the_input(work):
    (work / "sub").mkdir()
    os.symlink(work / "inp.csv", work / "sub" / "r.csv")
    with pytest.raises(OutputError, match="is the survey"):
        screen_to_files(work / "inp.csv", work / "f.toml", work / "sub" / "r.parquet", csv=True)
    with pytest.raises(OutputError, match="is the fleet file"):
        screen_to_files(work / "inp.csv", work / "f.toml", work / "r.parquet",
                        figure=work / "sub" / ".." / "f.toml")


def test_a_profile_file_named_in_the_survey_is_not_overwritten(work):
    shutil.copy(ROOT / "examples" / "profiles" / "pothole_iso_ab.csv", work / "p.csv")
    (work / "s.csv").write_text("id,depth_mm,width_mm,shape\nP,35,800,p.csv\n")
    before = (work / "p.csv").read_bytes()
    with pytest.raises(OutputError, match="profile file"):
        screen_to_files(work / "s.csv", work / "f.toml", work / "p.parquet", csv=True)
    assert (work / "p.csv").read_bytes() == before
    assert not list(work.glob("p.parquet")) and not _temps(work)


@pytest.mark.parametrize("out", ["nodir/X.parquet", "nodir/sub/X.parquet"])
def test_a_missing_output_folder_nested_or_not_is_one_clean_error(work, out):
    """Was: UnboundLocalError: cannot access local variable 'writers', exit 1."""
    (work / "bad.csv").write_text("id,depth_mm,width_mm\nA,x,1\n")
    before = _snapshot(work)
    p = _cli("screen", "bad.csv", "--fleet", "f.toml", "--out", out, cwd=work)
    assert p.returncode == 2, p.stderr
    assert p.stderr.startswith("error: --out ") and "does not exist" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
    assert _snapshot(work) == before


def test_siblings_this_run_does_not_write_are_removed(work):
    """Was: a survey with lon/lat into X, then one without into X, left the old X.geojson
    (and an old X.csv from --csv) beside the new X.parquet."""
    screen_to_files(work / "inp.csv", work / "f.toml", work / "X.parquet", csv=True,
                    figure=work / "X.png")
    assert {"X.geojson", "X.csv", "X.cases.csv", "X.png"} <= set(os.listdir(work))
    (work / "nogeo.csv").write_text(NO_GEO)
    rep = screen_to_files(work / "nogeo.csv", work / "f.toml", work / "X.parquet")
    assert sorted(Path(p).name for p in rep.removed) == ["X.cases.csv", "X.csv", "X.geojson",
                                                          "X.png"]
    left = sorted(p for p in os.listdir(work) if p.startswith("X."))
    assert left == ["X.cases.parquet", "X.parquet"]
    assert len(pd.read_parquet(work / "X.parquet")) == 1


def test_a_sibling_that_is_an_input_is_never_removed(work):
    """`dafgen screen X.csv --out X.parquet` (no --csv): X.csv is in the output set's names
    but it is the survey: it stays."""
    shutil.copy(work / "inp.csv", work / "X.csv")
    before = (work / "X.csv").read_bytes()
    rep = screen_to_files(work / "X.csv", work / "f.toml", work / "X.parquet")
    assert (work / "X.csv").read_bytes() == before
    assert str(work / "X.csv") not in rep.removed


def test_cli_lists_the_removed_siblings(work):
    (work / "r.geojson").write_text("{}")
    (work / "nogeo.csv").write_text(NO_GEO)
    p = _cli("screen", "nogeo.csv", "--fleet", "f.toml", "--out", "r.parquet", "--no-figure",
             cwd=work)
    assert p.returncode == 0, p.stderr
    assert "removed  r.geojson" in p.stdout and not (work / "r.geojson").exists()


@pytest.mark.slow  # two `dafgen screen` subprocesses, one killed mid-run (about 9 s)
def test_kill_9_leaves_old_or_new_files_and_the_next_run_cleans_the_temps(tmp_path):
    """A real kill -9 of `dafgen screen` mid-run (the issue: 5 orphan .X.*.tmp per kill,
    never cleaned): the outputs are absent or whole, and a clean rerun removes every
    temporary file the killed run left."""
    args = [*DAFGEN, "screen", str(SURVEY), "--fleet", str(FLEET),
            "--out", "X.parquet", "--csv", "--chunk-rows", "100", "--no-progress"]
    proc = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            cases = [p for p in tmp_path.glob(".X.cases.parquet.*.tmp") if p.stat().st_size]
            if cases:        # mid-run: the per-case table is being written
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the run ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    left = _temps(tmp_path)
    assert len(left) >= 4 and all(f".{proc.pid}." in n for n in left)
    assert not (tmp_path / "X.parquet").exists()          # never half of one
    small = tmp_path / "small.csv"
    small.write_text(NO_GEO)
    p = subprocess.run([*DAFGEN, "screen", str(small), "--fleet",
                        str(FLEET), "--out", "X.parquet", "--csv", "--no-progress"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert _temps(tmp_path) == []
    assert len(pd.read_parquet(tmp_path / "X.parquet")) == 1
    assert sorted(n for n in os.listdir(tmp_path) if n.startswith(".")) == []


@pytest.mark.slow  # a `dafgen screen` subprocess terminated mid-run (about 5 s)
def test_sigterm_mid_run_removes_the_temporary_files(tmp_path):
    """SIGTERM (``kill``; a batch system's time limit) is caught: exit 143, one line on
    stderr, no temporary file and no output left."""
    args = [*DAFGEN, "screen", str(SURVEY), "--fleet", str(FLEET), "--out", "X.parquet",
            "--csv", "--chunk-rows", "100", "--no-progress"]
    proc = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if [p for p in tmp_path.glob(".X.cases.parquet.*.tmp") if p.stat().st_size]:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be terminated"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert err.strip().splitlines() == ["dafgen: terminated (SIGTERM); temporary files removed"]
    assert os.listdir(tmp_path) == []
