"""dafgen.outputs: whole-or-nothing files, the input guard, the folder check, and the removal
of provably stale temporary files (issue 20)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from dafgen.outputs import (
    AtomicFile,
    OutputError,
    atomic_write_text,
    check_output_folder,
    refuse_overwriting_inputs,
    remove_stale_temps,
    same_file,
    temp_name_pattern,
)


def _dead_pid():
    """The pid of a process that has ended (reaped)."""
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_atomic_write_text_writes_whole_with_the_usual_mode(tmp_path):
    p = tmp_path / "a.txt"
    atomic_write_text(p, "x\ny\n")
    assert p.read_text() == "x\ny\n"
    mask = os.umask(0)
    os.umask(mask)
    assert (p.stat().st_mode & 0o777) == (0o666 & ~mask)
    assert sorted(os.listdir(tmp_path)) == ["a.txt"]


def test_atomic_file_removes_its_temp_on_an_exception(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with AtomicFile(p) as tmp:
            assert temp_name_pattern("a.txt").match(tmp.name)
            assert int(temp_name_pattern("a.txt").match(tmp.name)["pid"]) == os.getpid()
            tmp.write_text("new, half")
            raise KeyboardInterrupt
    assert p.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["a.txt"]


def test_stale_temps_are_removed_only_when_provably_stale(tmp_path):
    dead = _dead_pid()
    stale = tmp_path / f".r.parquet.{dead}.0123456789ab.tmp"
    mine = tmp_path / f".r.parquet.{os.getpid()}.0123456789ab.tmp"
    old_style = tmp_path / ".r.parquet.k3j2l9x.tmp"         # no pid: nothing proves it stale
    other = tmp_path / f".q.parquet.{dead}.0123456789ab.tmp"  # another destination's
    for f in (stale, mine, old_style, other):
        f.write_bytes(b"x" * 100)
    assert remove_stale_temps(tmp_path / "r.parquet") == [str(stale)]
    assert not stale.exists() and mine.exists() and old_style.exists() and other.exists()


def test_a_locked_temp_is_never_removed_even_with_a_dead_pid(tmp_path):
    """The lock is the second proof: a temp whose writer lives (holds the flock) stays, even
    if the pid in its name is not alive here (e.g. a writer on another host)."""
    import fcntl

    f = tmp_path / f".r.csv.{_dead_pid()}.0123456789ab.tmp"
    f.write_text("x")
    fd = os.open(f, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        # flock locks belong to the open file description: a second open in this process
        # conflicts like another process would
        assert remove_stale_temps(tmp_path / "r.csv") == []
        assert f.exists()
    finally:
        os.close(fd)
    assert remove_stale_temps(tmp_path / "r.csv") == [str(f)]


def test_atomic_file_cleans_stale_temps_of_its_destination(tmp_path):
    f = tmp_path / f".a.txt.{_dead_pid()}.00aa00aa00aa.tmp"
    f.write_text("debris")
    a = AtomicFile(tmp_path / "a.txt")
    with a as tmp:
        tmp.write_text("ok")
    assert a.removed_stale == [str(f)]
    assert sorted(os.listdir(tmp_path)) == ["a.txt"]


@pytest.mark.parametrize("out", ["nodir/X.parquet", "nodir/sub/X.parquet"])
def test_missing_output_folder_is_one_clear_error(tmp_path, out):
    with pytest.raises(OutputError, match=r"the output folder .*nodir.* does not exist"):
        check_output_folder(tmp_path / out, "--out")
    with pytest.raises(OutputError, match="does not exist"):
        atomic_write_text(tmp_path / out, "x")
    assert os.listdir(tmp_path) == []


def test_output_that_is_a_folder_or_under_a_file(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputError, match="is a folder"):
        check_output_folder(tmp_path)
    with pytest.raises(OutputError, match="is not a folder"):
        check_output_folder(tmp_path / "f" / "x.csv")


def test_same_file_sees_symlinks_dotdot_and_hard_links(tmp_path):
    a = tmp_path / "a.csv"
    a.write_text("x")
    (tmp_path / "d").mkdir()
    os.symlink(a, tmp_path / "link.csv")
    os.link(a, tmp_path / "hard.csv")
    assert same_file(a, tmp_path / "d" / ".." / "a.csv")
    assert same_file(a, tmp_path / "link.csv")
    assert same_file(a, tmp_path / "hard.csv")
    assert not same_file(a, tmp_path / "b.csv")


def test_refuse_overwriting_inputs_names_both(tmp_path):
    a = tmp_path / "s.csv"
    a.write_text("x")
    refuse_overwriting_inputs([("--out", tmp_path / "r.parquet")], [("the survey", a)])
    with pytest.raises(OutputError) as e:
        refuse_overwriting_inputs([("--out", tmp_path / "r.parquet"),
                                   ("the CSV copy", tmp_path / "s.csv")],
                                  [("the fleet file", None), ("the survey", a)])
    msg = str(e.value)
    assert "\n" not in msg and "the CSV copy" in msg and "the survey" in msg
    assert "never overwrites an input" in msg
