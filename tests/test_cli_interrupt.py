"""Ctrl-C and warnings on the real command line: ``dafgen`` runs as a subprocess.

* SIGINT sent to a running ``dafgen`` (a map in one process and with forked workers, a
  screening, a library generation) ends it with exit status 130 and stderr's last line
  ``dafgen: interrupted``, no traceback, and no output file, whole or partial, and no
  temporary file left in the output folder.
* A warning (``dafgen.checks.UnitsWarning``) prints as one line ``dafgen: warning: ...``,
  without the source line.
"""

import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DAFGEN = [sys.executable, "-m", "dafgen.cli"]


def _default_sigint():
    # a shell's background job inherits SIGINT ignored; the user's Ctrl-C case is SIG_DFL
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupt_when_running(argv, cwd, stream="stderr", extra_wait=0.5, timeout=120):
    """Start dafgen, wait for its first output on ``stream`` (it is inside the command),
    send SIGINT, return (returncode, stdout, stderr)."""
    p = subprocess.Popen(DAFGEN + argv, cwd=cwd, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, preexec_fn=_default_sigint)
    pipe = p.stderr if stream == "stderr" else p.stdout
    first = b""
    t0 = time.monotonic()
    while not first and time.monotonic() - t0 < timeout:
        ready, _, _ = select.select([pipe], [], [], 1.0)
        if ready:
            first = os.read(pipe.fileno(), 4096)
        if p.poll() is not None:
            break
    assert p.poll() is None, "dafgen finished before it could be interrupted"
    time.sleep(extra_wait)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=timeout)
    if stream == "stderr":
        err = first + err
    else:
        out = first + out
    return p.returncode, out.decode(), err.decode()


def _check_interrupted(code, err, folder):
    assert code == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.rstrip("\n").splitlines()[-1] == "dafgen: interrupted"
    assert sorted(p.name for p in folder.iterdir()) == []  # no output, no temporary file


@pytest.mark.parametrize("workers", [[], ["--workers", "2"]])
def test_ctrl_c_during_map(tmp_path, workers):
    out = tmp_path / "out"
    out.mkdir()
    # 160 000 whole-event points: tens of seconds, interrupted after its first output
    argv = ["map", "--quantity", "event-peak", "--widths", "0.2:3:400", "--speeds",
            "5:30:400", "--out", str(out / "m.png"), "--csv", str(out / "m.csv"), *workers]
    if workers:   # the first output is the first chunk's bar: send SIGINT before it
        p = subprocess.Popen(DAFGEN + argv, cwd=tmp_path, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, preexec_fn=_default_sigint)
        time.sleep(4.0)
        assert p.poll() is None
        p.send_signal(signal.SIGINT)
        o, e = p.communicate(timeout=120)
        code, err = p.returncode, e.decode()
    else:
        code, o, err = _interrupt_when_running(argv, tmp_path)
    _check_interrupted(code, err, out)
    assert "ForkProcess" not in err and "Process " not in err


def test_ctrl_c_during_screen(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    argv = [str(ROOT / "examples/survey/survey.csv"), "--fleet",
            str(ROOT / "examples/fleet/fleet.toml"), "--out", str(out / "r.parquet"), "--csv"]
    code, o, err = _interrupt_when_running(["screen", *argv], tmp_path, extra_wait=1.0)
    _check_interrupted(code, err, out)


def test_ctrl_c_during_generate(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    argv = ["generate", "--shapes", str(ROOT / "shapes"), "--out", str(out / "lib"),
            "--no-cache"]
    code, o, err = _interrupt_when_running(argv, tmp_path, stream="stdout", extra_wait=1.0)
    _check_interrupted(code, err, out)


def test_warnings_print_as_one_line(tmp_path):
    """A UnitsWarning raised inside a command: one line ``dafgen: warning: ...``."""
    code = (
        "import sys\n"
        "from dafgen.checks import warn_implausible\n"
        "import dafgen.cli.forces_command as f\n"
        "orig = f._forces_body\n"
        "def body(args, *a):\n"
        "    warn_implausible('--speed', 100.0, 70, 'm/s',\n"
        "                     'speed is in m/s: 100 km/h is 27.8 m/s')\n"
        "    return orig(args, *a)\n"
        "f._forces_body = body\n"
        "from dafgen.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n")
    r = subprocess.run([sys.executable, "-c", code, "forces", "--depth", "0.01", "--width",
                        "0.5", "--speed", "10"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    units = ("dafgen: warning: --speed = 100 m/s is over 70 m/s, implausible in SI units; "
             "speed is in m/s: 100 km/h is 27.8 m/s")
    assert lines[0] == units    # no source line after it, no file name
    assert lines[1:] == [ln for ln in lines[1:] if ln.startswith("dafgen: warning: lift-off")]
    assert "event peak" in r.stdout


def test_library_warnings_print_as_one_line_each(tmp_path):
    """Implausible units (a 20 m × 500 m pothole at 100 m/s): whatever the library warns
    prints as ``dafgen: warning: ...`` lines, no source line, no category name."""
    r = subprocess.run(DAFGEN + ["forces", "--depth", "20", "--width", "500", "--speed",
                                 "100"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert lines and all(ln.startswith("dafgen: warning: ") for ln in lines), lines
    assert "Warning:" not in r.stderr and "warnings.warn" not in r.stderr
