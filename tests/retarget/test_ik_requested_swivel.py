"""The requested-swivel fast accept."""
import numpy as np

from rig import humanoid
from retarget.ik import Limb

from .test_ik_limb import random_poses, within_limits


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
