"""The solver's own matrix -> quaternion step and the requested-swivel fast accept."""
import numpy as np

from rig import humanoid
from rig.rotation import matrix_to_quat, quat_to_matrix
from retarget.ik import Limb
from retarget.ik.quat import to_quat

from .test_ik_limb import random_poses, within_limits


def test_to_quat_agrees_with_rig_for_small_and_half_turns_into_a_strided_slot():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(3000, 4))
    q[:1000, 0] = 0.0            # half turns: w is never the pivot
    q[1000:2000, 0] += 4.0       # small turns: w always is
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    m = quat_to_matrix(q)
    for rows in (slice(0, 3000), slice(1000, 3000), slice(0, 1000), slice(1000, 2000)):
        out = np.full((len(q[rows]), 3, 4), np.nan)
        got = to_quat(m[rows], out[:, 1])
        want = matrix_to_quat(m[rows])
        assert np.abs(got - want).max() < 1e-15
        assert np.abs(out[:, 1] - want).max() < 1e-15 and np.isnan(out[:, 0]).all()
        # the same rotation, w >= 0
        assert np.abs(quat_to_matrix(got) - m[rows]).max() < 1e-14 and (got[:, 0] >= 0).all()


def test_requested_swivels_answer_per_row_whatever_else_is_in_the_batch():
    rng = np.random.default_rng(11)
    limb = Limb(humanoid(1), "l_hip", "l_knee", "l_talocrural")
    q0, g0 = random_poses(limb, 600, rng)
    x = limb.forward(q0)
    sw = rng.uniform(-np.pi, np.pi, 600)
    q, info = limb.solve(x, g0, swivel=sw)
    assert np.all(within_limits(limb, q[info.limits_ok]))
    kept = np.abs(np.angle(np.exp(1j * (info.swivel - sw)))) == 0.0
    assert 0 < kept.sum() < 600          # both kinds of rows are in the batch
    # rows whose request was within the limits and rows that were moved, each solved on their own: the first keep
    # their request exactly; the second land on the same run end (a root of arccos near +-1 moves by ~1e-12 with
    # the last bit of its argument, which numpy's vector loops may round differently in another batch)
    for rows, tol in ((kept, 0.0), (~kept, 1e-9)):
        qs, inf = limb.solve(x[rows], g0[rows], swivel=sw[rows])
        assert np.abs(inf.swivel - info.swivel[rows]).max() <= tol
        assert np.abs(qs - q[rows]).max() <= max(tol, 1e-12)   # the same swivel; cos/sin of it may round apart
        assert np.array_equal(inf.limits_ok, info.limits_ok[rows])
    assert np.abs(limb.forward(q[info.ok]) - x[info.ok]).max() < 1e-9
