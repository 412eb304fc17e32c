"""Built-in vehicle models (SI units: kg, kg·m², N/m, N·s/m, m, Hz).

- :func:`sdof`: the damped single-DOF oscillator of Section 7.1;
- :func:`quarter_car`: the paper's 2-DOF model, Fig. 2(a) and Section 7.2;
- :func:`half_car`: a 4-DOF bounce/pitch/two-axle model, Fig. 2(b);
- :func:`golden_car`: the IRI reference quarter-car ("Golden Car").

Every model carries its static wheel load [N] (positive pressing on the road) from gravity,
g = 9.80665 m/s² (``Vehicle(static_load="gravity", vertical_dofs=...)``): the quarter-car
(m1 + 2 m2)·g on its one axle (392 kN with the paper's values), the half-car per axle, the
SDOF m·g, the Golden Car 1.15·m_s·g (per kg of sprung mass with the default m_s = 1 kg).
Pass ``static_load=[...]`` (N per contact) to override, or ``static_load=None`` for none.
"""

from __future__ import annotations

import numpy as np

from dafgen.vehicle.vehicle import Vehicle

__all__ = ["sdof", "quarter_car", "half_car", "golden_car"]


def _gravity(kwargs, vertical_dofs):
    """Default static load: the vehicle's own weight (``static_load="gravity"``)."""
    kwargs.setdefault("static_load", "gravity")
    if isinstance(kwargs["static_load"], str) and kwargs["static_load"] == "gravity":
        kwargs.setdefault("vertical_dofs", vertical_dofs)


_RULES = {"mass": ("a finite mass > 0 kg", lambda x: x > 0),
          "inertia": ("a finite pitch inertia > 0 kg·m²", lambda x: x > 0),
          "stiffness": ("a finite stiffness > 0 N/m", lambda x: x > 0),
          "damping": ("a finite damping ≥ 0 N·s/m", lambda x: x >= 0),
          "length": ("a finite distance ≥ 0 m", lambda x: x >= 0),
          "count": ("a finite number > 0", lambda x: x > 0),
          "frequency": ("a finite frequency > 0 Hz", lambda x: x > 0),
          "ratio": ("finite and ≥ 0 (0: undamped)", lambda x: x >= 0)}


def _check(name, value, kind):
    """Validate one model parameter (scalar or tuple); ValueError "NAME must be …; got …"."""
    rule, test = _RULES[kind]
    for x in np.atleast_1d(value):
        if isinstance(x, (bool, np.bool_, str)) or not isinstance(
                x, (int, float, np.integer, np.floating)):
            raise ValueError(f"{name} must be {rule}; got {value!r}")
        if not (np.isfinite(x) and test(x)):
            raise ValueError(f"{name} must be {rule}; got "
                             f"{x.item() if isinstance(x, np.generic) else x!r}")


def _spring(k):
    """2×2 stiffness (or damping) matrix of one element k between two DOFs."""
    return k * np.array([[1.0, -1.0], [-1.0, 1.0]])


def sdof(f0, zeta, k, **kwargs):
    """Single-DOF oscillator on one contact (Section 7.1): a mass on a spring k and damper c.

    Parameters
    ----------
    f0 : float
        Undamped natural frequency [Hz]; the mass is m = k / (2π f0)² [kg].
    zeta : float
        Damping ratio ζ ≥ 0 [-]; c = 2 ζ √(k m) [N·s/m]; ζ = 0 is undamped (marginally
        stable, see :class:`dafgen.Vehicle`). ζ > 1 gives two real (overdamped)
        modes; ζ = 1 exactly is defective (critically damped) and raises ValueError.
    k : float
        Spring (tire) stiffness [N/m]. The contact is at the mass: K_int = k, C_int = c.
    """
    _check("f0", f0, "frequency")
    _check("k", k, "stiffness")
    _check("zeta", zeta, "ratio")
    m = k / (2 * np.pi * f0) ** 2
    c = 2 * zeta * np.sqrt(k * m)
    _gravity(kwargs, [0])
    return Vehicle([[m]], [[0.0]], [[0.0]], [[1.0]], [[k]], [[c]], [0.0], **kwargs)


def quarter_car(m1=3.6e4, m2=2.0e3, k1=4.0e6, k2=1.2e7, c1=8.0e4, c2=4.0e4, wheels=2,
                **kwargs):
    """The paper's quarter-car (Fig. 2(a), Section 7.2): one axle under a sprung mass.

    Coordinates z = [body z1, axle z2] [m]; contact S_v = [0, 1] (the axle); m = 1.

    Reading of the printed parameters. The defaults are the paper's: m1 = 3.6e4 kg,
    m2 = 2.0e3 kg, k1 = 4e6 N/m, k2 = 1.2e7 N/m, c1 = 8e4 N·s/m, c2 = 4e4 N·s/m. Section 2
    gives K_int = 2 k2 and C_int = 2 c2: the axle stands on ``wheels`` = 2 wheels. The
    reported figures follow when *every* wheel-station value is per wheel, i.e. m2, k1, c1,
    k2 and c2 are per side of the axle and m1 is the sprung mass the axle carries:

        M = diag(m1, 2 m2),  K̄ = 2 k1 [[1, −1], [−1, 1]],  C̄ = 2 c1 [[1, −1], [−1, 1]],
        K_int = 2 k2,  C_int = 2 c2.

    This gives undamped-model (damped) frequencies 2.047 (2.046) Hz and 14.29 (13.34) Hz and
    modal damping −Re λ/|λ| = 10.1 % and 34.6 %, and with k1 = 2e6 N/m damped 1.542 Hz and
    12.29 Hz with 16.9 % and 36.8 %: the paper's 2.05 (2.05), 14.3 (13.3), 10 %, 35 % and
    1.54, 12.3, 17 %, 37 % to the printed rounding. The naive reading (M = diag(m1, m2),
    suspension k1, c1, tire 2 k2, 2 c2 or k2, c2) gives 1.45 Hz for body bounce. (Equivalent
    eigenvalues come from half the body, m1/2, on one wheel station; the forces here are
    those of the whole axle, K_int = 2 k2, as in Section 2.)
    """
    for name, val, kind in (("m1", m1, "mass"), ("m2", m2, "mass"), ("k1", k1, "stiffness"),
                            ("k2", k2, "stiffness"), ("c1", c1, "damping"),
                            ("c2", c2, "damping"), ("wheels", wheels, "count")):
        _check(name, val, kind)
    w = float(wheels)
    M = np.diag([m1, w * m2])
    _gravity(kwargs, [0, 1])
    return Vehicle(M, _spring(w * k1), _spring(w * c1), [[0.0, 1.0]], [[w * k2]], [[w * c2]],
                   [0.0], **kwargs)


def half_car(m_body=10500.0, I_pitch=50000.0, m_axle=(900.0, 900.0), k_s=(6e6, 6e6),
             c_s=(1e4, 1e4), k_t=(1.75e6, 1.75e6), c_t=(0.0, 0.0), a_front=2.5, a_rear=2.5,
             **kwargs):
    """4-DOF half-car (Fig. 2(b)): body bounce and pitch on two axles, m = 2 contacts.

    Coordinates z = [body bounce z_b [m], body pitch θ [rad, nose up], front axle z_1 [m],
    rear axle z_2 [m]]; S_v picks the two axles (as in Section 2). The front axle meets the
    pothole first: axle_positions = [0, a_front + a_rear] [m]. The body points above the
    axles move z_b + a_front θ and z_b − a_rear θ.

    Parameters (defaults: the 2-axle truck of the VBI-2D toolbox, D. Cantero,
    github.com/DanielCanteroNTNU/VBI-2D, file E01_Example.m, 'Vehicle_2': body 10 500 kg,
    pitch inertia 50 000 kg·m², per axle suspension k_s = 6e6 N/m and c_s = 1e4 N·s/m,
    axle mass 900 kg, tire k_t = 1.75e6 N/m with no tire damping, axles ±2.5 m from the
    centre of gravity; that file cites no source for them):

    m_body [kg], I_pitch [kg·m²], m_axle (front, rear) [kg], k_s, c_s (front, rear)
    suspension [N/m, N·s/m], k_t, c_t (front, rear) tire [N/m, N·s/m], a_front, a_rear
    distances of the axles from the centre of gravity [m].
    """
    for name, val, kind in (("m_body", m_body, "mass"), ("I_pitch", I_pitch, "inertia"),
                            ("m_axle", m_axle, "mass"), ("k_s", k_s, "stiffness"),
                            ("c_s", c_s, "damping"), ("k_t", k_t, "stiffness"),
                            ("c_t", c_t, "damping"), ("a_front", a_front, "length"),
                            ("a_rear", a_rear, "length")):
        _check(name, val, kind)
    for name, val in (("m_axle", m_axle), ("k_s", k_s), ("c_s", c_s), ("k_t", k_t),
                      ("c_t", c_t)):
        if np.shape(val) != (2,):
            raise ValueError(f"{name} must be two values (front, rear); got {val!r}")
    mf, mr = m_axle
    M = np.diag([m_body, I_pitch, mf, mr])

    def frame(kf, kr):
        # body point displacement u_f = z_b + a_f θ − z_1, u_r = z_b − a_r θ − z_2
        T = np.array([[1.0, a_front, -1.0, 0.0], [1.0, -a_rear, 0.0, -1.0]])
        return T.T @ np.diag([kf, kr]) @ T

    K = frame(*k_s)
    C = frame(*c_s)
    S = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    _gravity(kwargs, [0, 2, 3])
    return Vehicle(M, K, C, S, np.diag(k_t), np.diag(c_t), [0.0, a_front + a_rear], **kwargs)


def golden_car(m_s=1.0, **kwargs):
    """The IRI reference quarter-car, the "Golden Car".

    Ratios from Sayers, Gillespie & Queiroz, "The International Road Roughness Experiment",
    World Bank Technical Paper 46 (1986), and ASTM E1926: k_t/m_s = 653 s⁻²,
    k_s/m_s = 63.3 s⁻², c_s/m_s = 6.0 s⁻¹, m_u/m_s = 0.15, no tire damping.

    ``m_s`` is the sprung mass [kg] (default 1 kg, so forces are per kg of sprung mass).
    Coordinates z = [sprung z_s, unsprung z_u] [m]; the contact is the unsprung mass.
    """
    _check("m_s", m_s, "mass")
    M = np.diag([m_s, 0.15 * m_s])
    _gravity(kwargs, [0, 1])
    return Vehicle(M, _spring(63.3 * m_s), _spring(6.0 * m_s), [[0.0, 1.0]], [[653.0 * m_s]],
                   [[0.0]], [0.0], **kwargs)
