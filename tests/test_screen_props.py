"""Property tests of the screening's row validation (hypothesis): any cell text gives either a
computed row or a row with an error naming the column, never an exception and never a
dropped row; the verdict matches an independent statement of the rules."""

from __future__ import annotations

import math

import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dafgen.screening.run import screen


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    p = tmp_path_factory.mktemp("fleet") / "fleet.toml"
    p.write_text('[[vehicle]]\nname = "s"\nmodel = "sdof"\nshare = 1.0\nspeeds = [12.5]\n')
    return p


numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                    st.floats(0.001, 0.5).map(lambda x: f"{x:.4f}"),
                    st.sampled_from(["", " ", "abc", "1e400", "-0.0", "0", "nan", "0x10",
                                     "1,5", "２"]),
                    st.text(max_size=6))
shapes = st.one_of(st.sampled_from(["", "cosine", "half_sine", "poly4"]), st.text(max_size=8))


def _valid_number(text, hi, lo=0.0):
    """Whether the screening must accept the cell: lo < x ≤ hi (a width ≥ 1e-6 m, the
    runtime's MIN_WIDTH, written here by hand)."""
    t = text.strip()
    if not t:
        return False
    try:
        x = float(t)
    except ValueError:
        x = None
    y = pd.to_numeric(pd.Series([t], dtype=object), errors="coerce").iloc[0]
    if x is None:
        return False if pd.isna(y) else None     # both refuse: invalid; disagree: skip
    if pd.isna(y) and not math.isnan(x):
        return None
    return math.isfinite(x) and (x >= lo if lo > 0 else x > 0) and x <= hi


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(numbers, numbers, shapes), min_size=1, max_size=6))
def test_any_cells_give_a_result_or_an_error_per_row(fleet, cells):
    from dafgen.library import known_shapes

    df = pd.DataFrame({"id": [f"r{i}" for i in range(len(cells))],
                       "depth": [c[0] for c in cells], "width": [c[1] for c in cells],
                       "shape": [c[2] for c in cells]}, dtype=object)
    out = screen(df, fleet)
    assert list(out["row"]) == list(range(1, len(cells) + 1))
    for (d, w, s), err in zip(cells, out["error"]):
        shape_ok = (s.strip() or "cosine") in known_shapes()
        # pandas' own float parser is the screening's: texts Python's float() refuses
        # but pandas accepts (or vice versa) are not the point here, so skip them
        dv, wv = _valid_number(d, 1.0), _valid_number(w, 50.0, lo=1e-6)
        if dv is None or wv is None:
            assert isinstance(err, str)
            continue
        expected_ok = dv and wv and shape_ok
        assert (err == "") == expected_ok, (d, w, s, err)
        if not dv:
            assert "depth=" in err
        if not wv:
            assert "width=" in err
        if not shape_ok:
            assert "shape=" in err
