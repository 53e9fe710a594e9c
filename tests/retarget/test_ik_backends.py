"""The compiled kernel and the numpy reference path give the same answer, row for row, flags included."""
import numpy as np
import pytest

from rig import humanoid
from rig.rotation import euler_to_matrix
from retarget import RetargetError
from retarget.ik import Limb, ServoLimb

SK = humanoid(1)
LIMBS = [("l_hip", "l_knee", "l_talocrural"), ("r_shoulder", "r_elbow", "r_radiocarpal")]
MODES = ["position", "orientation", "requested", "orientation_requested", "reference", "orientation_reference",
         "world_base"]


@pytest.mark.parametrize("names", LIMBS)
@pytest.mark.parametrize("mode", MODES)
def test_backends_agree_on_random_targets(names, mode):
    ref, fast = Limb(SK, *names, backend="numpy"), Limb(SK, *names, backend="numba")
    rng = np.random.default_rng(len(mode) + 100 * len(names[0]))
    n = 10_000
    # anywhere up to 1.3x the reach (a quarter out of reach) with any orientation: many targets are infeasible
    x = rng.uniform(-1.3, 1.3, (n, 3)) * ref.reach[1]
    g = euler_to_matrix(rng.uniform(-np.pi, np.pi, (n, 3))) if "orientation" in mode else None
    kw = {}
    if "requested" in mode:
        kw["swivel"] = rng.uniform(-4.0, 4.0, n)
    if "reference" in mode:
        kw["reference"] = rng.uniform(-1.0, 1.0, (n, 3))
    if mode == "world_base":
        base = np.tile(np.eye(4), (n, 1, 1))
        base[:, :3, :3] = euler_to_matrix(rng.uniform(-1, 1, (n, 3)))
        base[:, :3, 3] = rng.uniform(-1, 1, (n, 3))
        kw["base"] = base
        x = x + base[:, :3, 3]
    qa, ia = ref.solve(x, g, **kw)
    qb, ib = fast.solve(x, g, **kw)
    assert 0 < ia.limits_ok.mean() < 1 and 0 < ia.reached.mean() < 1   # both kinds of row are exercised
    for f in ("reached", "limits_ok"):
        assert np.array_equal(getattr(ia, f), getattr(ib, f)), f
    assert np.abs(qa - qb).max() < 1e-12
    for f in ("miss", "swivel", "angles", "error", "orientation_error"):
        assert np.abs(getattr(ia, f) - getattr(ib, f)).max() < 1e-12, f


def test_single_targets_agree_and_bad_backend_is_refused():
    ref, fast = Limb(SK, "l_hip", "l_knee", "l_talocrural", backend="numpy"), \
        Limb(SK, "l_hip", "l_knee", "l_talocrural", backend="numba")
    rng = np.random.default_rng(1)
    for t, o in zip(rng.uniform(-1, 1, (50, 3)), euler_to_matrix(rng.uniform(-2, 2, (50, 3)))):
        for goal in (None, o):
            (qa, ia), (qb, ib) = ref.solve(t, goal), fast.solve(t, goal)
            assert qb.shape == (3, 4) and np.abs(qa - qb).max() < 1e-12
            assert bool(ia.limits_ok) == bool(ib.limits_ok) and bool(ia.reached) == bool(ib.reached)
    with pytest.raises(RetargetError, match="backend"):
        Limb(SK, "l_hip", "l_knee", "l_talocrural", backend="cuda")


def test_servo_limbs_take_the_backend_too():
    from pathlib import Path
    from robot.profile import load_profile
    # the puppet arm: three shoulder servos, the elbow, two wrist servos (the wrist's pin only matters with an
    # orientation, so position solves run on the kernel)
    prof = load_profile(Path(__file__).resolve().parents[2] / "profiles" / "sim_puppet_arm.toml")
    a = ServoLimb(prof, "l_shoulder", "l_elbow", "l_radiocarpal", backend="numpy")
    b = ServoLimb(prof, "l_shoulder", "l_elbow", "l_radiocarpal", backend="numba")
    assert b.backend == "numba" and b._compiled is not None
    x = np.random.default_rng(2).uniform(-1.2, 1.2, (5000, 3)) * a.reach[1]
    (qa, ia), (qb, ib) = a.solve(x), b.solve(x)
    assert 0 < ia.limits_ok.mean() and 0 < ia.reached.mean() < 1
    assert np.abs(qa - qb).max() < 1e-12 and np.array_equal(ia.limits_ok, ib.limits_ok)
    assert np.abs(ia.actuators - ib.actuators).max() < 1e-12
