import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rig.rotation import (euler_to_matrix, is_rotation, matrix_to_euler, matrix_to_quat, quat_from_axis_angle,
                          quat_from_euler, quat_mul, quat_rotate, quat_slerp, quat_to_axis_angle, quat_to_euler,
                          quat_to_matrix, wrap_angle)

ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]
angles = arrays(np.float64, (8, 3), elements=st.floats(-np.pi, np.pi, allow_nan=False))
quats = arrays(np.float64, (8, 4), elements=st.floats(-1, 1, allow_nan=False)).filter(
    lambda q: np.all(np.linalg.norm(q, axis=-1) > 1e-3))


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_intrinsic_order_means_left_to_right_product():
    a = (0.3, -0.7, 1.1)
    assert np.allclose(euler_to_matrix(a, "ZYX"), _rz(0.3) @ _ry(-0.7) @ _rx(1.1))
    assert np.allclose(euler_to_matrix(a, "XYZ"), _rx(0.3) @ _ry(-0.7) @ _rz(1.1))
    assert np.allclose(euler_to_matrix(a, "YXZ"), _ry(0.3) @ _rx(-0.7) @ _rz(1.1))


@settings(max_examples=60, deadline=None)
@given(angles, st.sampled_from(ORDERS))
def test_euler_round_trip_gives_the_same_rotation(a, order):
    m = euler_to_matrix(a, order)
    back = matrix_to_euler(m, order)
    assert np.allclose(euler_to_matrix(back, order), m, atol=1e-9)
    assert np.allclose(quat_to_matrix(quat_from_euler(a, order)), m, atol=1e-12)
    assert np.allclose(euler_to_matrix(quat_to_euler(quat_from_euler(a, order), order), order), m, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(quats)
def test_quaternion_matrix_round_trip(q):
    m = quat_to_matrix(q)
    assert np.allclose(m @ np.swapaxes(m, -1, -2), np.eye(3), atol=1e-12)
    assert np.allclose(quat_to_matrix(matrix_to_quat(m)), m, atol=1e-12)


def test_half_turns_survive_matrix_to_quaternion():
    axes = np.random.default_rng(0).normal(size=(500, 3))
    q = quat_from_axis_angle(axes, np.full(500, np.pi))
    assert np.allclose(quat_to_matrix(matrix_to_quat(quat_to_matrix(q))), quat_to_matrix(q), atol=1e-12)


def test_gimbal_lock_still_reproduces_the_rotation():
    for order in ORDERS:
        a = np.array([0.4, np.pi / 2, -0.2])
        m = euler_to_matrix(a, order)
        assert np.allclose(euler_to_matrix(matrix_to_euler(m, order), order), m, atol=1e-9)


def test_products_and_vector_rotation_agree_with_matrices():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(2, 50, 4))
    v = rng.normal(size=(50, 3))
    assert np.allclose(quat_to_matrix(quat_mul(a, b)), quat_to_matrix(a) @ quat_to_matrix(b))
    assert np.allclose(quat_rotate(a, v), np.einsum("nij,nj->ni", quat_to_matrix(a), v))


def test_slerp_moves_at_constant_angular_rate():
    a = quat_from_axis_angle([0, 1, 0], 0.0)
    b = quat_from_axis_angle([0, 1, 0], 2.0)
    t = np.linspace(0, 1, 5)
    axis, ang = quat_to_axis_angle(quat_slerp(a, b, t))
    assert np.allclose(ang, 2.0 * t)
    # the shorter arc: -b is the same rotation
    assert np.allclose(quat_to_matrix(quat_slerp(a, -b, 0.5)), quat_to_matrix(quat_from_axis_angle([0, 1, 0], 1.0)))


def test_matrix_to_quat_for_small_and_half_turns_into_a_strided_slot():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(3000, 4))
    q[:1000, 0] = 0.0            # half turns: w is never the pivot
    q[1000:2000, 0] += 4.0       # small turns: w always is
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    m = quat_to_matrix(q)
    for rows in (slice(0, 3000), slice(1000, 3000), slice(0, 1000), slice(1000, 2000)):
        out = np.full((len(q[rows]), 3, 4), np.nan)
        got = matrix_to_quat(m[rows], out[:, 1])
        assert np.shares_memory(got, out)
        assert np.abs(out[:, 1] - matrix_to_quat(m[rows])).max() == 0.0 and np.isnan(out[:, 0]).all()
        # the same rotation, w >= 0
        assert np.abs(quat_to_matrix(got) - m[rows]).max() < 1e-14 and (got[:, 0] >= 0).all()


def test_wrap_angle_is_into_minus_pi_exclusive_pi_inclusive():
    x = np.array([0.0, np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 2 * np.pi, np.nextafter(np.pi, 4), 0.5 - 6 * np.pi])
    w = wrap_angle(x)
    assert np.all((w > -np.pi) & (w <= np.pi))
    assert np.allclose(w, [0.0, np.pi, np.pi, np.pi, np.pi, 0.0, np.pi, 0.5], atol=1e-12)
    assert np.isnan(wrap_angle(np.nan)) and np.ndim(wrap_angle(1.0)) == 0
    rng = np.random.default_rng(4)
    a = rng.uniform(-50, 50, 1000)
    assert np.allclose(np.exp(1j * wrap_angle(a)), np.exp(1j * a))     # the same angle, one turn representative


def test_is_rotation_checks_orthonormal_right_handed_and_finite():
    r = euler_to_matrix(np.random.default_rng(5).uniform(-3, 3, (50, 3)))
    assert is_rotation(r).all() and is_rotation(r[0]).shape == ()
    assert not is_rotation(-r).any()                        # reflections
    assert not is_rotation(r * 1.001).any()                 # not orthonormal
    bad = r.copy()
    bad[:, 0, 0] = np.nan
    assert not is_rotation(bad).any()


ALL_ORDERS = ORDERS + [o.lower() for o in ORDERS]


def test_lowercase_orders_are_extrinsic_the_reversed_intrinsic_order():
    # extrinsic "zyx" turns about the fixed z, then the fixed y, then the fixed x: R = Rx(a2) Ry(a1) Rz(a0)
    a = (0.3, -0.7, 1.1)
    assert np.allclose(euler_to_matrix(a, "zyx"), _rx(1.1) @ _ry(-0.7) @ _rz(0.3))
    assert np.allclose(euler_to_matrix(a, "xyz"), _rz(1.1) @ _ry(-0.7) @ _rx(0.3))
    rng = np.random.default_rng(8)
    e = rng.uniform(-1.2, 1.2, (200, 3))
    for order in ORDERS:
        rev = order[::-1]
        assert np.allclose(euler_to_matrix(e, order.lower()), euler_to_matrix(e[:, ::-1], rev), atol=1e-14)
        m = euler_to_matrix(e, order)
        assert np.allclose(matrix_to_euler(m, rev.lower()), matrix_to_euler(m, order)[:, ::-1], atol=1e-12)
        assert np.allclose(quat_from_euler(e, order.lower()), quat_from_euler(e[:, ::-1], rev), atol=1e-14)
        assert np.allclose(quat_to_euler(quat_from_euler(e, order.lower()), order.lower()), e, atol=1e-9)
    # the two readings differ: a user's extrinsic order is not silently taken as intrinsic
    assert not np.allclose(euler_to_matrix(a, "zyx"), euler_to_matrix(a, "ZYX"))


@settings(max_examples=40, deadline=None)
@given(angles, st.sampled_from(ALL_ORDERS))
def test_both_cases_round_trip(a, order):
    m = euler_to_matrix(a, order)
    assert np.allclose(euler_to_matrix(matrix_to_euler(m, order), order), m, atol=1e-9)
    assert np.allclose(quat_to_matrix(quat_from_euler(a, order)), m, atol=1e-12)


def test_euler_orders_read_as_scipy_reads_them():
    Rotation = pytest.importorskip("scipy.spatial.transform").Rotation
    rng = np.random.default_rng(9)
    e = rng.uniform(-1.3, 1.3, (300, 3))           # away from gimbal lock: one angle triple per rotation
    for order in ALL_ORDERS:
        want = Rotation.from_euler(order, e).as_matrix()
        assert np.allclose(euler_to_matrix(e, order), want, atol=1e-14), order
        assert np.allclose(matrix_to_euler(want, order), Rotation.from_matrix(want).as_euler(order), atol=1e-10)
        q = Rotation.from_euler(order, e).as_quat(scalar_first=True)
        q *= np.where(q[:, :1] < 0, -1.0, 1.0)
        assert np.allclose(quat_from_euler(e, order), q, atol=1e-14), order


@pytest.mark.parametrize("order", ["Zyx", "xYZ", "XXY", "XY", "ABC", "", None])
def test_mixed_case_or_bad_orders_are_one_clear_error(order):
    with pytest.raises(ValueError, match="uppercase .intrinsic. or all lowercase .extrinsic."):
        euler_to_matrix((0.1, 0.2, 0.3), order)
