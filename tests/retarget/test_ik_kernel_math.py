"""The compiled kernel's scalar helpers are the numpy functions of rig.rotation, value for value: one angle wrap,
one matrix -> quaternion, one rotation check, each with a single compiled copy held to its numpy original here."""
import math

import numpy as np
import pytest

pytest.importorskip("numba")

from rig.rotation import euler_to_matrix, is_rotation, matrix_to_quat, quat_to_matrix, wrap_angle  # noqa: E402
from retarget.ik import kernel_math  # noqa: E402


def test_wrap_is_rig_wrap_angle_bit_for_bit():
    rng = np.random.default_rng(5)
    pi = math.pi
    special = [0.0, -0.0, pi, -pi, 2 * pi, -2 * pi, 3 * pi, -3 * pi, 4 * pi, 1e-300, -1e-300, 1e300,
               np.nextafter(pi, 0), np.nextafter(pi, 4), np.nextafter(-pi, 0), np.nextafter(-pi, -4), 7 * pi, -7 * pi]
    x = np.concatenate([special, rng.uniform(-20, 20, 5000), rng.uniform(-1e4, 1e4, 1000)])
    want = wrap_angle(x)
    got = np.array([kernel_math.wrap(float(v)) for v in x])
    assert np.array_equal(got.view(np.int64), want.view(np.int64))      # the same bits, signed zeros included
    assert np.all((want > -pi) & (want <= pi))
    assert wrap_angle(-pi) == pi and wrap_angle(pi) == pi


def test_quat_into_is_rig_matrix_to_quat_for_every_pivot():
    rng = np.random.default_rng(6)
    q = rng.normal(size=(4000, 4))
    for k in range(4):
        q[k * 1000:k * 1000 + 500, k] += 4.0          # each component the pivot in turn
    q[3500:, 0] = 0.0                                   # half turns
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    m = quat_to_matrix(q)
    want = matrix_to_quat(m)
    got = np.zeros((len(m), 1, 4))
    for row in range(len(m)):
        kernel_math.quat_into(m[row], got, row, 0)
    assert np.abs(got[:, 0] - want).max() < 1e-15


def test_is_rotation_is_rigs_check():
    rng = np.random.default_rng(7)
    r = euler_to_matrix(rng.uniform(-np.pi, np.pi, (600, 3)))
    r[100:200] += rng.normal(size=(100, 3, 3)) * 1e-8     # within the 1e-6 tolerance
    r[200:300] += rng.normal(size=(100, 3, 3)) * 1e-4     # outside it
    r[300:400] *= -1.0                                    # reflections
    r[400:450, 1, 2] = np.nan
    r[450:500, 0, 0] = np.inf
    r[500:550] = 0.0
    want = is_rotation(r)
    got = np.array([kernel_math.is_rotation(r, row) for row in range(len(r))])
    assert np.array_equal(got, want)
    assert want[:200].all() and not want[200:550].any() and want[550:].all()
