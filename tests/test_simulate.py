"""The analytic forces after the pothole against direct time integration of Eq. (1)."""

import numpy as np
import pytest

from dafgen import models
from dafgen.vehicle.simulation import simulate
from dafgen.vehicle.vehicle import Vehicle


def _shape(name):
    from dafgen.library import daf

    return daf(name)


def _tandem(L=3.0):
    """Two identical decoupled quarter-cars in tandem (all eigenvalues double)."""
    spring = np.array([[1.0, -1.0], [-1.0, 1.0]])
    Z = np.zeros((2, 2))
    M = np.diag([400.0, 40.0, 400.0, 40.0])
    K = np.block([[2e4 * spring, Z], [Z, 2e4 * spring]])
    C = np.block([[1500.0 * spring, Z], [Z, 1500.0 * spring]])
    S = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    return Vehicle(M, K, C, S, np.diag([2e5, 2e5]), np.diag([100.0, 100.0]), [0.0, L])


VEHICLES = {
    "sdof_10": lambda: models.sdof(2.0, 0.1, 1e6),
    "sdof_99": lambda: models.sdof(2.0, 0.99, 1e6),
    "sdof_near_critical": lambda: models.sdof(2.0, 1.0 - 1e-8, 1e6),
    "sdof_overdamped": lambda: models.sdof(2.0, 1.5, 1e6),
    "quarter_car": models.quarter_car,
    "quarter_car_air": lambda: models.quarter_car(k1=2e6),
    "half_car": models.half_car,
    "half_car_overdamped_axles": lambda: models.half_car(c_s=(4e5, 4e5), c_t=(2e3, 2e3)),
    "tandem_repeated": _tandem,
    "golden_car": lambda: models.golden_car(250.0),
}

CASES = [
    # vehicle, shape, depth [m], width [m], speed [m/s]
    ("sdof_10", "cosine", 0.02, 0.3, 2.0),
    ("sdof_10", "half_sine", 0.02, 1.0, 20.0),
    ("sdof_99", "poly2", 0.01, 0.5, 3.0),
    ("sdof_near_critical", "cosine", 0.01, 0.5, 5.0),
    ("sdof_overdamped", "half_sine", 0.02, 0.5, 5.0),
    ("sdof_overdamped", "poly4", -0.01, 2.0, 4.0),
    ("quarter_car", "cosine", 0.01, 0.4, 3.0),
    ("quarter_car", "half_sine", 0.01, 0.4, 3.0),
    ("quarter_car", "poly2", 0.01, 0.4, 3.0),
    ("quarter_car", "poly4", 0.01, 0.4, 3.0),
    ("quarter_car", "cosine", 0.01, 2.0, 25.0),
    ("quarter_car_air", "poly4", 0.01, 0.8, 10.0),
    ("half_car", "cosine", 0.02, 0.5, 8.0),
    ("half_car", "half_sine", 0.02, 1.5, 20.0),
    ("half_car", "poly4", 0.02, 6.0, 15.0),  # b > wheelbase: both axles in at once
    ("half_car_overdamped_axles", "poly2", 0.02, 0.7, 12.0),
    ("tandem_repeated", "cosine", 0.03, 0.6, 7.0),
    ("tandem_repeated", "half_sine", 0.03, 0.2, 2.5),
    ("golden_car", "poly2", 0.01, 0.25, 22.2),
]


@pytest.mark.parametrize("vname,shape,depth,width,speed", CASES)
def test_contact_force_matches_time_integration(vname, shape, depth, width, speed):
    veh = VEHICLES[vname]()
    mod = _shape(shape)
    sim = simulate(veh, mod, depth, width, speed, t_after=1.0, n_points=801)
    res = veh.pothole(mod, depth, width, speed)
    assert sim.passage_time == pytest.approx(float(res.passage_time), rel=1e-15)
    F = res.contact_force(sim.t)
    scale = np.max(np.abs(sim.force))
    assert scale > 0
    err = np.max(np.abs(F - sim.force)) / scale
    assert err < 1e-7, f"{vname}/{shape}: worst error {err:.2e} of max|F| = {scale:.3g} N"


def test_case_list_covers_the_required_ground():
    veh = {k: VEHICLES[k]() for k in VEHICLES}
    assert any(np.any(v.eigenvalues.imag == 0) and v.n_contacts == 2 for v in veh.values())
    assert any(np.any(v.multiplicity > 1) for v in veh.values())
    assert {c[1] for c in CASES} >= {"cosine", "half_sine", "poly2", "poly4"}


def test_total_peak_against_integrated_history():
    veh = models.quarter_car()
    mod = _shape("cosine")
    res = veh.pothole(mod, 0.01, 0.5, 4.0)
    sim = simulate(veh, mod, 0.01, 0.5, 4.0, t_after=3.0, n_points=30001)
    sampled = np.max(np.abs(sim.force), axis=0)
    # the true maximum lies between the sampled one and the sampled one plus the sampling
    # error ½|F''|h² ≤ ½ (max|λ| h)² max|F|
    h = sim.t[1] - sim.t[0]
    slack = 0.5 * (np.max(np.abs(veh.eigenvalues)) * h) ** 2
    assert np.all(res.total_peak >= sampled * (1 - 1e-9))
    assert np.all(res.total_peak <= sampled * (1 + slack))


def test_user_shape_object_and_errors():
    class Bare:
        @staticmethod
        def phi(g):
            return np.zeros_like(g)

    veh = models.sdof(2.0, 0.2, 1e5)
    with pytest.raises(ValueError, match="lacks shape, slope"):
        simulate(veh, Bare, 0.01, 0.5, 5.0)
    with pytest.raises(ValueError, match="speed must be > 0"):
        simulate(veh, _shape("cosine"), 0.01, 0.5, 0.0)
    with pytest.raises(ValueError, match="width must be > 0"):
        simulate(veh, _shape("cosine"), 0.01, -0.5, 5.0)
    with pytest.raises(ValueError, match="t_eval"):
        simulate(veh, _shape("cosine"), 0.01, 0.5, 5.0, t_eval=[-1.0, 0.0])
    modal = Vehicle.from_modal(veh.eigenvalues, [[1.0]], [1.0], [[1e5]], [[0.0]], [0.0])
    with pytest.raises(ValueError, match="matrices"):
        simulate(modal, _shape("cosine"), 0.01, 0.5, 5.0)
