"""The full 3D model: planar reduction, conservation laws, an independent solver, validation."""
import math

import numpy as np
import pytest

from hy51lib import HY51, HY51_3D, Body, euler3d, planar
from hy51lib.core.euler3d import dop853_3d
from hy51lib.euler3d import (angle_rates, angles_to_quaternion, aphelion_section_3d,
                             angular_momentum, kernel_params, kinetic_energy, obliquity,
                             quaternion_section, quaternion_to_angles, rotation_matrix)

PAPER_ANGLES = (-0.01, -0.01, math.pi)
PAPER_OMEGA = (0.01, -0.005, 964.0)


# ----------------------------------------------------------------------------- geometry

def test_angle_conversions_round_trip():
    rng = np.random.default_rng(5)
    y = np.column_stack([rng.uniform(-3, 3, 50), rng.uniform(-1.5, 1.5, 50),
                         rng.uniform(-3, 3, 50)])
    q = angles_to_quaternion(y)
    assert np.allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-15)
    assert np.allclose(quaternion_to_angles(q), y, atol=1e-12)
    assert np.allclose(quaternion_to_angles(-q), y, atol=1e-12)  # q and -q: one orientation
    # R = R_x(y1) R_y(y2) R_z(y3), built by hand for one case.
    y1, y2, y3 = 0.3, -0.2, 1.1
    Rx = np.array([[1, 0, 0], [0, math.cos(y1), -math.sin(y1)], [0, math.sin(y1), math.cos(y1)]])
    Ry = np.array([[math.cos(y2), 0, math.sin(y2)], [0, 1, 0], [-math.sin(y2), 0, math.cos(y2)]])
    Rz = np.array([[math.cos(y3), -math.sin(y3), 0], [math.sin(y3), math.cos(y3), 0], [0, 0, 1]])
    assert np.allclose(rotation_matrix(angles_to_quaternion([y1, y2, y3])), Rx @ Ry @ Rz,
                       atol=1e-15)
    # Planar state: C along the orbit normal, obliquity zero.
    assert obliquity([0.0, 0.0, 2.0]) == 0.0
    assert math.isclose(float(obliquity([0.3, 0.0, 2.0])), 0.3, rel_tol=1e-12)


def test_angle_rates_against_finite_differences():
    # Body rates from the kinematics q' = q (x) (0, w)/2, compared with d(angles)/dt.
    y = np.array([0.2, -0.3, 0.7])
    w = np.array([0.4, -1.3, 2.1])
    q = angles_to_quaternion(y)
    h = 1e-6
    qw = np.concatenate(([0.0], w))
    dq = 0.5 * euler3d.quaternion_product(q, qw)
    yp = quaternion_to_angles(q + h * dq)
    ym = quaternion_to_angles(q - h * dq)
    assert np.allclose((yp - ym) / (2 * h), angle_rates(y, w), atol=1e-8)


# ----------------------------------------------------------------------------- planar reduction

@pytest.mark.parametrize("theta0, w0", [(math.pi, 964.0), (0.3, 1203.37)])
def test_planar_reduction(theta0, w0):
    """C normal to the orbit and Omega1 = Omega2 = 0 is the planar model, sigma = (B-A)/C.

    Both kernels run tighter than their defaults: the planar one at its tightest, with
    stops at every apse (at its defaults it is only good to ~1e-6 n over 20 orbits at
    these spins, measured against a heyoka Taylor integration), the 3D one at 1e-13
    (at its default 1e-12 it is good to ~2e-9 n at 964 n but ~2e-8 n at 1203 n).
    """
    body = HY51_3D
    flat = body.replace(moments=None, sigma=body.sigma)
    n = 20
    ang, om = aphelion_section_3d([0.0, 0.0, theta0], [0.0, 0.0, w0], n, body, rtol=1e-13,
                                  atol=1e-13)
    th, w = planar.aphelion_section(theta0, w0, n, flat, rtol=1e-15, atol=1e-15,
                                    perihelia=True)[:2]
    assert np.max(np.abs(om[:, 2] - w)) < 1e-8
    assert np.max(np.abs(ang[:, 2] - th)) < 1e-7  # y3 is the unwrapped planar theta
    assert np.all(ang[:, :2] == 0.0) and np.all(om[:, :2] == 0.0)  # stays exactly planar


# ----------------------------------------------------------------------------- torque off

def test_free_rigid_body_conservation():
    """Without torque, energy, |L| and the inertial L are constants; |q| = 1 at every stop."""
    body = HY51_3D
    I = np.array(body.moments)
    y0 = np.array([0.4, -0.6, 1.0])
    w0 = np.array([3.0, -5.0, 8.0])  # tumbling: well away from every principal axis
    n = 6
    q, w, psi, steps = quaternion_section(angles_to_quaternion(y0), w0, n, body, torque=False,
                                          rtol=1e-13, atol=1e-13)
    T = kinetic_energy(w, I)
    L = np.linalg.norm(angular_momentum(w, I), axis=-1)
    assert np.max(np.abs(T / T[0] - 1)) < 1e-12
    assert np.max(np.abs(L / L[0] - 1)) < 1e-12
    Lin = angular_momentum(w, I, q)
    assert np.max(np.abs(Lin - Lin[0])) / L[0] < 1e-10
    assert np.max(np.abs(np.linalg.norm(q, axis=-1) - 1)) < 1e-15
    # And the unrenormalised kernel keeps |q| = 1 by itself to near the tolerance.
    y = np.concatenate((q[0], w0, [0.0]))
    out = np.empty((1, 8))
    status, done, _, _ = dop853_3d(-math.pi, y, np.array([math.pi]), kernel_params(body, False),
                                    1e-13, 1e-13, np.zeros(8), 0.0, 10**7, out)
    assert status == 0 and abs(np.linalg.norm(out[0, :4]) - 1) < 1e-11


def test_free_rigid_body_at_964():
    """Fast spin about C, torque off: Omega3 is constant up to the free nutation (tiny)."""
    ang, om = aphelion_section_3d(PAPER_ANGLES, PAPER_OMEGA, 3, HY51_3D, torque=False)
    I = np.array(HY51_3D.moments)
    T = kinetic_energy(om, I)
    assert np.max(np.abs(T / T[0] - 1)) < 1e-12
    assert np.max(np.abs(om[:, 2] - 964.0)) < 1e-6
    # y3 advances by 964 turns per orbit (mod the tiny nutation): the unwrapping works.
    assert np.allclose(np.diff(ang[:, 2]), 964.0 * 2 * math.pi, atol=1e-3)


# ----------------------------------------------------------------------------- independent solver

def _heyoka_time_domain(body, angles0, omega0, n_orbits, tol=1e-15):
    """Independent reference: heyoka Taylor integration in M = n t, rotation matrix R (9)
    and body rates (3), the Sun direction from heyoka's own Kepler solve kepE(e, M)."""
    pytest.importorskip("heyoka")
    # R_x(y1) R_y(y2) R_z(y3), built from elementary rotations (not from a quaternion).
    y1, y2, y3 = angles0
    Rx = np.array([[1, 0, 0], [0, math.cos(y1), -math.sin(y1)], [0, math.sin(y1), math.cos(y1)]])
    Ry = np.array([[math.cos(y2), 0, math.sin(y2)], [0, 1, 0], [-math.sin(y2), 0, math.cos(y2)]])
    Rz = np.array([[math.cos(y3), -math.sin(y3), 0], [math.sin(y3), math.cos(y3), 0], [0, 0, 1]])
    R0 = Rx @ Ry @ Rz
    from hy51lib.testing import peers
    ta = peers.heyoka_euler3d(body, tol)
    ta.state[:] = list(R0.ravel()) + list(omega0)
    grid = -math.pi + 2 * math.pi * np.arange(n_orbits + 1)
    res = ta.propagate_grid(grid, max_delta_t=0.5)
    out = res[-1]
    Rs = out[:, :9].reshape(-1, 3, 3)
    ang = np.column_stack([np.arctan2(-Rs[:, 1, 2], Rs[:, 2, 2]), np.arcsin(Rs[:, 0, 2]),
                           np.arctan2(-Rs[:, 0, 1], Rs[:, 0, 0])])
    return ang, out[:, 9:12]


def test_against_heyoka_tilted_start():
    """5 orbits from the paper's tilted start at the default tolerances: body rates to
    1e-8 n, tilts to 1e-10 rad, the spin angle (~3e4 rad of accumulated turns) to 1e-8 rad.

    (Measured: ~2e-9 n, ~1e-12 rad and ~1e-9 rad.)"""
    n = 5
    ang, om = aphelion_section_3d(PAPER_ANGLES, PAPER_OMEGA, n, HY51_3D)
    ang_ref, om_ref = _heyoka_time_domain(HY51_3D, PAPER_ANGLES, PAPER_OMEGA, n)
    assert np.max(np.abs(om - om_ref)) < 1e-8
    dang = ang - ang_ref
    dang[:, 2] = np.remainder(dang[:, 2] + math.pi, 2 * math.pi) - math.pi
    assert np.max(np.abs(dang[:, :2])) < 1e-10
    assert np.max(np.abs(dang[:, 2])) < 1e-8
    # The tilted start really exercises the 3D terms.
    assert np.max(np.abs(om[:, :2])) > 0.3  # grown from 0.01 n by the perihelion torques


def test_perihelia_and_aphelia_consistent():
    n = 3
    a1, w1 = aphelion_section_3d(PAPER_ANGLES, PAPER_OMEGA, n, HY51_3D)
    a2, w2, ap, wp = aphelion_section_3d(PAPER_ANGLES, PAPER_OMEGA, n, HY51_3D, perihelia=True)
    assert ap.shape == (n, 3) and wp.shape == (n, 3) and a2.shape == (n + 1, 3)
    assert np.max(np.abs(w1 - w2)) < 1e-8 and np.max(np.abs(a1 - a2)) < 1e-9
    # y3 at perihelion lies half way (in turns) between the aphelia.
    assert np.all((ap[:, 2] > a2[:-1, 2]) & (ap[:, 2] < a2[1:, 2]))


def test_zero_orbits():
    ang, om = aphelion_section_3d(PAPER_ANGLES, PAPER_OMEGA, 0, body=HY51_3D)
    assert ang.shape == (1, 3) and om.shape == (1, 3)
    assert np.allclose(ang[0], PAPER_ANGLES, atol=1e-15) and np.all(om[0] == PAPER_OMEGA)


# ----------------------------------------------------------------------------- validation

@pytest.fixture
def no_kernel(monkeypatch):
    """Fail if compiled code runs: validation must come first."""
    def boom(*a, **k):
        raise AssertionError("compiled code ran before validation")
    monkeypatch.setattr(euler3d, "integrate_stops_3d", boom)


def test_rejects_nonfinite_angles(no_kernel):
    with pytest.raises(ValueError, match="angles0 must be finite"):
        aphelion_section_3d([0.0, float("nan"), 1.0], PAPER_OMEGA, 3, body=HY51_3D)


def test_rejects_nonfinite_rates(no_kernel):
    with pytest.raises(ValueError, match="omega0 must be finite"):
        aphelion_section_3d(PAPER_ANGLES, [0.0, 0.0, float("inf")], 3, body=HY51_3D)


def test_rejects_wrong_angle_shape(no_kernel):
    with pytest.raises(ValueError, match=r"angles0 must have shape \(3,\)"):
        aphelion_section_3d([0.0, 1.0], PAPER_OMEGA, 3, body=HY51_3D)


def test_rejects_wrong_rate_shape(no_kernel):
    with pytest.raises(ValueError, match=r"omega0 must have shape \(3,\)"):
        aphelion_section_3d(PAPER_ANGLES, [[0.0, 0.0, 964.0]], 3, body=HY51_3D)


def test_rejects_non_numeric_angles(no_kernel):
    with pytest.raises(ValueError, match="angles0 must be 3 finite real numbers"):
        aphelion_section_3d(["a", "b", "c"], PAPER_OMEGA, 3, body=HY51_3D)


def test_rejects_negative_n_orbits(no_kernel):
    with pytest.raises(ValueError, match="n_orbits must be an integer >= 0"):
        aphelion_section_3d(PAPER_ANGLES, PAPER_OMEGA, -1, body=HY51_3D)


def test_rejects_non_integer_n_orbits(no_kernel):
    with pytest.raises(ValueError, match="n_orbits must be an integer >= 0"):
        aphelion_section_3d(PAPER_ANGLES, PAPER_OMEGA, 2.5, body=HY51_3D)


def test_rejects_body_without_moments(no_kernel):
    with pytest.raises(ValueError, match="body must have principal moments"):
        aphelion_section_3d(PAPER_ANGLES, PAPER_OMEGA, 3, body=HY51)


def test_rejects_non_body(no_kernel):
    with pytest.raises(ValueError, match="body must be a hy51lib.Body"):
        aphelion_section_3d(PAPER_ANGLES, PAPER_OMEGA, 3, body={"e": 0.9})


def test_rejects_bad_tolerance(no_kernel):
    with pytest.raises(ValueError, match=r"rtol must be in \[1e-16, 1e-3\]"):
        aphelion_section_3d(PAPER_ANGLES, PAPER_OMEGA, 3, rtol=0.1, body=HY51_3D)


def test_rejects_non_bool_torque(no_kernel):
    with pytest.raises(ValueError, match="torque must be True or False"):
        aphelion_section_3d(PAPER_ANGLES, PAPER_OMEGA, 3, torque="no", body=HY51_3D)


def test_rejects_zero_quaternion(no_kernel):
    with pytest.raises(ValueError, match="q0 must be finite and non-zero"):
        quaternion_section([0.0, 0.0, 0.0, 0.0], PAPER_OMEGA, 3, body=HY51_3D)


def test_body_moments_other_body():
    # Any body with moments serves (here a less elongated one on a milder orbit).
    b = Body(e=0.5, period=1000.0, moments=(0.8, 0.9, 1.0))
    ang, om = aphelion_section_3d([0.01, 0.02, 0.3], [0.1, 0.0, 5.0], 2, b)
    assert np.all(np.isfinite(ang)) and np.all(np.isfinite(om))
