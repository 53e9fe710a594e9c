"""The other motions of Fig 7.9: running, jumping, squatting and forearm motion."""
import numpy as np
import pytest

from retarget import RetargetError
from retarget.gait.checks import foot_slip
from retarget.gait.motions import forearm, jump, run, squat


def _ground(clip):
    return float(clip.skeleton.site_positions()[:, 1].min())


def _feet_low(clip):
    """(F,) lowest point of each foot above the ground: (left, right)."""
    s = clip.site_positions()
    n = [x.name for x in clip.skeleton.sites]
    g = _ground(clip)
    left = np.minimum(s[:, n.index("l_heel"), 1], s[:, n.index("l_toe_tip"), 1]) - g
    right = np.minimum(s[:, n.index("r_heel"), 1], s[:, n.index("r_toe_tip"), 1]) - g
    return left, right


def test_a_run_has_flight_phases_and_planted_stances():
    r = run(height=1.75, speed=3.0, duration=5.0)
    left, right = _feet_low(r.clip)
    airborne = (left > 0.002) & (right > 0.002)
    steps = (r.plan.end - r.plan.start > 1.9 * r.timing.step_length_m).sum()
    # count the separate flights: at least one between each pair of full strides
    flights = np.sum(np.diff(airborne.astype(int)) == 1)
    assert flights >= steps
    assert min(left.min(), right.min()) >= -1e-9
    assert foot_slip(r.clip, {0: r.curves["l_state"], 1: r.curves["r_state"]}) < 1e-3
    z = r.curves["pelvis"][:, 2]
    assert (z[-1] - z[0]) / r.clip.duration > 1.5  # running speed overall, starts and stops included


def test_a_jump_leaves_the_ground_by_the_asked_height():
    c = jump(height=1.75, jump_height=0.2)
    y = c.positions()[:, 0, 1]
    left, right = _feet_low(c)
    assert y.max() - y[0] == pytest.approx(0.2 - 0.02 * 0.912, abs=0.02)  # take-off from nearly straight legs
    assert ((left > 0.1) & (right > 0.1)).any()
    assert min(left.min(), right.min()) >= -1e-9
    np.testing.assert_allclose(c.positions()[-1], c.positions()[0], atol=1e-4)  # lands back where it stood


def test_a_squat_sinks_with_the_feet_flat_and_still():
    c = squat(height=1.75, depth=0.25, reps=2)
    y = c.positions()[:, 0, 1]
    assert y[0] - y.min() == pytest.approx(0.25 * 0.912, rel=0.05)
    left, right = _feet_low(c)
    assert min(left.min(), right.min()) >= -1e-9
    names = [x.name for x in c.skeleton.sites]
    feet = [names.index(n) for n in ("l_heel", "l_toe_tip", "r_heel", "r_toe_tip")]
    s = c.site_positions()[:, feet]
    assert np.abs(s - s[0]).max() < 1e-3  # heels and toes stay where they were
    knee = np.degrees(c.euler("YZX")[:, c.skeleton.index("l_knee"), 2])
    assert knee.max() > 60.0


def test_forearm_motion_curls_the_elbow_with_the_rest_still():
    c = forearm(height=1.75, side="r", reps=2)
    e = np.degrees(c.euler("YZX"))
    elbow = e[:, c.skeleton.index("r_elbow"), 2]
    assert elbow.min() < -100.0  # a curl well past a right angle (elbow flexion is -x)
    assert np.abs(e[:, c.skeleton.index("l_elbow")]).max() < 1e-9
    w = c.positions()[:, c.skeleton.index("r_radiocarpal")]
    sh = c.positions()[:, c.skeleton.index("r_shoulder")]
    assert (w[:, 1] > sh[:, 1] - 0.2).any()  # the wrist comes up near the shoulder


def test_bad_motion_requests_are_refused():
    with pytest.raises(RetargetError, match="depth"):
        squat(depth=0.9)
    with pytest.raises(RetargetError, match="side"):
        forearm(side="x")
    with pytest.raises(RetargetError, match="duty"):
        run(duty=0.7)
