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
        shape_ok = s.strip() in known_shapes()   # an empty cell is a bad row, not cosine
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


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from(["A", "B", "C", "a", "A ", "1", "01", "", "x" * 40, "é"]),
                max_size=30),
       st.integers(1, 7))
def test_duplicate_ids_found_whatever_the_chunks(ids, chunk):
    """SurveyChecks, chunk by chunk, against collections.Counter over the whole column: the
    same duplicate count, the same number of repeated rows, the first few names in order of
    their first repeat (ids are compared stripped; empty ids are a row error, not a
    duplicate)."""
    import collections
    import warnings

    from dafgen.screening.stream import SurveyChecks
    from dafgen.screening.survey import Columns, SurveyWarning

    cs = Columns(id="id", depth="depth", depth_scale=1.0, width="width", width_scale=1.0)
    checks = SurveyChecks("s.csv", cs)
    for a in range(0, len(ids), chunk):
        checks.see(pd.DataFrame({"id": pd.Series(ids[a:a + chunk], dtype=object)}))
    stripped = [i.strip() for i in ids if i.strip()]
    count = collections.Counter(stripped)
    dups = {k for k, v in count.items() if v > 1}
    seen, order = set(), []
    for i in stripped:
        if i in seen and i not in order:
            order.append(i)
        seen.add(i)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        checks.finish()
    if not dups:
        assert rec == []
        return
    (w,) = rec
    assert w.category is SurveyWarning
    msg = str(w.message)
    assert msg.startswith(f"s.csv: {len(dups)} duplicate id")
    assert f"on {sum(count[k] - 1 for k in dups)} row(s)" in msg
    assert "(" + ", ".join(repr(x) for x in order[:5]) in msg
