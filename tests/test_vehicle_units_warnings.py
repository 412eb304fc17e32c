"""Implausible units on Vehicle.pothole (issue 19 item 1, library part): one UnitsWarning
line per parameter with its fix; plausible inputs stay silent; bad inputs still raise."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from dafgen import models
from dafgen.checks import UnitsWarning, warn_feature_units


def _caught(fn):
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        fn()
    return [w for w in rec if issubclass(w.category, UnitsWarning)]


@pytest.mark.parametrize("kw, text", [
    (dict(depth=20.0), "depth = 20 m is over 0.5 m, implausible in SI units; depth is in "
                       "metres: 20 mm is 0.02 m"),
    (dict(depth=-0.8), "depth = 0.8 m is over 0.5 m"),
    (dict(width=500.0), "width = 500 m is over 20 m, implausible in SI units; width is in "
                        "metres: 500 mm is 0.5 m"),
    (dict(speed=np.array([10.0, 100.0])), "speed = 100 m/s is over 70 m/s, implausible in SI "
                                          "units; speed is in m/s: 100 km/h is 27.8 m/s"),
])
def test_one_line_warning_with_the_fix(kw, text):
    args = dict(depth=0.02, width=0.5, speed=10.0) | kw
    qc = models.quarter_car()
    got = _caught(lambda: qc.pothole("cosine", args["depth"], args["width"], args["speed"]))
    assert len(got) == 1
    msg = str(got[0].message)
    assert msg.startswith(text) and "\n" not in msg
    assert got[0].filename == __file__  # the warning names the user's line


def test_figures_do_not_warn():
    """The paper's SDOF curves (dafgen.figures) use widths up to 30 m on purpose."""
    from dafgen.figures import sdof_curves

    assert _caught(lambda: sdof_curves("cosine", np.linspace(0.01, 3.0, 20), 0.1)) == []


def test_the_cli_values_are_warned(capsys):
    from dafgen.cli import main

    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        code = main(["forces", "--vehicle", "car", "--shape", "cosine", "--depth", "0.02",
                     "--width", "0.5", "--speed", "100"])
    err = capsys.readouterr().err + "".join(str(w.message) for w in rec)
    assert code == 0 and "speed = 100 m/s is over 70 m/s" in err and "27.8 m/s" in err


def test_footprint_path_warns_too_and_plausible_inputs_are_silent():
    qc = models.quarter_car()
    got = _caught(lambda: qc.pothole("cosine", 0.02, 0.5, np.array([80.0]), footprint=0.2))
    assert [str(w.message).split(" is over")[0] for w in got] == ["speed = 80 m/s"]
    assert got[0].filename == __file__
    assert _caught(lambda: qc.pothole("cosine", 0.5, 20.0, np.array([5.0, 70.0]))) == []


def test_all_three_and_the_rules_still_apply():
    qc = models.quarter_car()
    got = _caught(lambda: qc.pothole("cosine", 20.0, 500.0, 100.0))
    assert [str(w.message).split(" =")[0] for w in got] == ["depth", "width", "speed"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnitsWarning)  # bad inputs: the error, no warning
        with pytest.raises(ValueError, match="speed must be > 0"):
            qc.pothole("cosine", 0.02, 0.5, -100.0)
        with pytest.raises(ValueError, match="not strings"):
            qc.pothole("cosine", "20", 0.5, 10.0)
        with pytest.raises(ValueError, match="width must be > 0"):
            qc.pothole("cosine", 0.02, -50.0, 10.0)
    assert warn_feature_units(depth="x", width=None, speed=None) == 0  # left to the checks
    assert _caught(lambda: warn_feature_units(speed=[1.0, np.nan])) == []
