"""The documented array layouts of PotholeResponse and RoadResponse (issue 19 item 12):
every batch entry equals the scalar computation of its own case."""

from __future__ import annotations

import numpy as np

from dafgen import Road, models


def test_width_by_speed_grid_layout():
    hc = models.half_car()
    b = np.array([[0.4], [0.9]])  # (W, 1)
    v = np.array([8.0, 15.0, 25.0])  # (S,)
    t = np.linspace(0.0, 1.2, 7)  # (T,)
    res = hc.pothole("cosine", 0.02, b, v)
    assert res.force(t).shape == (2, 3, 7, 2)
    assert res.event_peak.shape == (2, 3, 2) and res.complex_amplitude.shape == (2, 3, 2, 4)
    assert res.contact_force(t).shape == (2, 3, 7, 2) and res.passage_time.shape == (2, 3)
    for i in range(2):
        for j in range(3):
            one = hc.pothole("cosine", 0.02, float(b[i, 0]), float(v[j]))
            assert one.force(t).shape == (7, 2)
            assert np.allclose(res.force(t)[i, j], one.force(t), rtol=1e-12, atol=1e-9)
            assert np.allclose(res.event_peak[i, j], one.event_peak, rtol=1e-12)


def test_road_over_many_speeds_layout():
    qc = models.quarter_car()
    road = Road([(0.0, "cosine", 0.02, 0.5), (2.0, "triangle", -0.01, 1.0)])
    v = np.array([10.0, 20.0])
    t = np.linspace(0.0, 0.5, 5)
    res = qc.traverse(road, v)
    assert res.force(t).shape == (2, 5, 1) and res.event_peak.shape == (2, 1)
    for j in range(2):
        one = qc.traverse(road, v[j:j + 1])
        assert np.allclose(res.force(t)[j], one.force(t)[0], rtol=1e-12, atol=1e-9)
