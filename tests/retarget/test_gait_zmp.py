"""The robot walk by ZMP preview control: its planned ZMP stays on the soles with the profile's margin over a 20-step
walk, a turn in place and a start/stop; the joints stay inside their limits; a walk too fast for the servos is
slowed with a note or refused before anything is sent."""
import math
from pathlib import Path

import numpy as np
import pytest

from retarget.errors import RetargetError
from retarget.gait import Path as GaitPath
from retarget.gait.checks import foot_slip, swing_clearance, walk_summary
from retarget.gait.robot import RobotGait, walk_as_set
from retarget.gait.swing import lift_profile, smooth_trapezoid
from retarget.gait.zmp_preview import preview_gains, track
from robot.errors import RobotError
from robot.profile import load_profile, parse_profile

PROFILES = Path(__file__).resolve().parents[2] / "profiles"
PROFILE = PROFILES / "sim_humanoid.toml"


@pytest.fixture(scope="module")
def gait():
    return RobotGait(walk_as_set(load_profile(PROFILE)))     # the generator itself: never switched to [walk.fast]


@pytest.fixture(scope="module")
def straight(gait):
    return gait.walk(speed=0.2, duration=16.0)   # 16 s: slowed for torque (~95 steps/min) it still takes 20 steps


def _within_limits(gait, rw):
    lo, hi = gait.profile.limits
    assert np.all(rw.angles >= lo - 1e-9) and np.all(rw.angles <= hi + 1e-9)
    rate = np.abs(np.diff(rw.angles, axis=0)) * rw.clip.rate
    vmax = np.array([a.max_velocity for a in gait.profile.actuators])
    assert np.all(rate <= vmax + 1e-9)


def _zmp_on_the_soles(gait, rw):
    margin = float(gait.cfg["zmp_margin"])
    assert margin == pytest.approx(0.01)
    assert rw.balance["min_planned_margin"] >= margin          # the plan, against the planned soles
    assert np.all(rw.balance["planned_margin"] >= margin)
    assert rw.balance["min_margin"] >= margin                  # the solved body's multi-body CoM, on its own soles
    assert rw.min_zmp_margin >= margin


def test_the_default_robot_walk_is_the_zmp_walk(gait):
    assert gait.cfg["generator"] == "zmp"
    rw = gait.walk(duration=3.0)
    assert rw.clip.meta["generator"] == "retarget.gait.robot_walk"


def test_a_20_step_walk_at_0_2_m_s_keeps_its_zmp_on_the_soles(gait, straight):
    rw = straight
    # on XM430s the swing's rotor inertia and the stance knee's load bind before the speed limit: slowed, said so
    assert len(rw.notes) == 1 and "torque" in rw.notes[0] and "lowered" in rw.notes[0]
    assert 0.05 < rw.result.timing.speed_mps < 0.2
    assert rw.result.plan.steps >= 20
    _zmp_on_the_soles(gait, rw)
    _within_limits(gait, rw)
    assert rw.result.ik_ok.all()                                # every sole exactly where the plan puts it
    r = rw.result
    states = {0: r.curves["l_state"], 1: r.curves["r_state"]}
    assert foot_slip(r.clip, states) < 1e-6
    assert swing_clearance(r.clip, states, gait.ground) >= -1e-9
    travelled = r.curves["pelvis"][-1, 2] - r.curves["pelvis"][0, 2]
    assert travelled == pytest.approx(r.plan.distance, abs=0.01)
    assert travelled > 1.0                                      # 20 steps of 7 cm (slowed for torque)


def test_the_walk_starts_and_ends_standing(gait):
    rw = gait.walk(speed=0.2, duration=3.0)
    _zmp_on_the_soles(gait, rw)
    _within_limits(gait, rw)
    speed = np.abs(np.diff(rw.angles, axis=0)).max(axis=1) * rw.clip.rate
    assert speed[:3].max() < 0.05 and speed[-3:].max() < 0.05   # still at both ends (rad/s)
    stand = gait.zmp.stand_angles
    np.testing.assert_allclose(rw.angles[0], stand, atol=0.02)
    np.testing.assert_allclose(rw.angles[-1], stand, atol=0.02)
    com = rw.balance["com_plan"]
    c = rw.result.curves
    feet = 0.5 * (c["l_ankle"][-1] + c["r_ankle"][-1])
    assert abs(com[-1, 0] - feet[0]) < 2e-3                      # the CoM comes to rest between the feet


def test_a_turn_in_place(gait):
    rw = gait.walk(turn=math.pi / 2, duration=8.0)
    _zmp_on_the_soles(gait, rw)
    _within_limits(gait, rw)
    yaw = rw.result.curves["pelvic_rotation"]
    assert yaw[-1] == pytest.approx(math.pi / 2, abs=1e-9)
    assert np.all(np.diff(yaw) >= -1e-12)                       # it turns one way, to the left
    root = rw.result.curves["pelvis"]
    assert np.linalg.norm(root[-1, [0, 2]] - root[0, [0, 2]]) < 0.03   # on the spot
    # the feet end side by side facing +X (turned 90 deg left): the left foot now on the -Z side
    d = rw.result.curves["l_ankle"][-1] - rw.result.curves["r_ankle"][-1]
    assert abs(d[0]) < 1e-9 and d[2] < -0.05


def test_a_turn_too_sharp_for_the_time_says_how_long_it_needs(gait):
    with pytest.raises(RetargetError, match=r"give it at least \d+\.\d s"):
        gait.walk(turn=math.pi, duration=3.0)


def test_a_walk_on_an_arc_turns_with_the_path(gait):
    rw = gait.walk(speed=0.2, duration=8.0, path=GaitPath.arc(0.6))
    _zmp_on_the_soles(gait, rw)
    _within_limits(gait, rw)
    yaw = rw.result.curves["pelvic_rotation"]
    assert yaw[-1] == pytest.approx(rw.result.plan.distance / 0.6, abs=1e-6)


def test_a_walk_too_fast_for_the_servos_is_slowed_and_says_so(gait):
    rw = gait.walk(speed=0.6, duration=6.0)
    assert rw.result.timing.speed_mps < 0.6
    assert any(("max_velocity" in n or "torque" in n) and "lowered" in n for n in rw.notes)
    _within_limits(gait, rw)
    _zmp_on_the_soles(gait, rw)
    # slowed to the servos, not far below them: the binding limit (torque here) is nearly used up
    assert 0.8 < rw.balance["servo_load"][1] <= 1.0


def test_a_walk_the_servos_slow_is_planned_again_with_the_fast_settings():
    robot = load_profile(PROFILE)
    assert robot.walk["fast"] == {"stance_knee_flexion": 1.1, "shaped_swing": True, "stabilizer_knee": 1.0}
    rw = RobotGait(robot).walk(speed=0.2, duration=4.0)
    # as set, the stance knee's torque slows it (to ~0.14-0.19 m/s); with [walk.fast] it keeps 0.2 m/s, and says so
    assert rw.notes[0].startswith("as set, the servos slow this walk to ") and "[walk.fast]" in rw.notes[0]
    assert rw.result.timing.speed_mps == pytest.approx(0.2, abs=1e-6)
    assert rw.profile.walk["stance_knee_flexion"] == 1.1 and rw.profile.walk["stabilizer_knee"] == 1.0
    assert "fast" not in rw.profile.walk and rw.profile.actuators == robot.actuators
    fast = RobotGait(rw.profile)
    assert fast.cfg["shaped_swing"] is True
    _zmp_on_the_soles(fast, rw)
    _within_limits(fast, rw)
    # a walk its own settings carry is left alone
    slow = RobotGait(robot).walk(speed=0.08, duration=3.0)
    assert slow.profile is robot and not any("[walk.fast]" in n for n in slow.notes)


def test_a_walk_the_servos_cannot_make_is_refused(tmp_path):
    slow = tmp_path / "slow.toml"
    slow.write_text(PROFILE.read_text().replace("max_velocity = 3.6", "max_velocity = 0.05"))
    with pytest.raises(RetargetError, match="max_velocity"):
        RobotGait(load_profile(slow)).walk(speed=0.2, duration=4.0)


def test_walk_summary_and_plot_take_a_zmp_walk(tmp_path, gait):
    from retarget.gait.plots import plot_walk

    rw = gait.walk(speed=0.2, duration=3.0)
    s = walk_summary(rw.result, min_zmp_margin=rw.min_zmp_margin)
    assert s["max_stance_foot_slip_m"] < 1e-6 and s["min_swing_clearance_m"] >= -1e-9
    plot_walk(rw.result, tmp_path / "g.png")
    assert (tmp_path / "g.png").stat().st_size > 10_000


def test_other_humanoid_profiles_walk(gait):
    for name in ("op3_xm430_humanoid", "sts3215_humanoid16", "damiao_humanoid12"):
        g = RobotGait(load_profile(PROFILES / f"{name}.toml"))
        rw = g.walk(duration=4.0)
        _within_limits(g, rw)
        assert rw.balance["min_planned_margin"] >= 0.01, name


def test_walk_fields_are_checked_with_their_line():
    text = PROFILE.read_text()
    for bad, msg in (("foot_lift = 0.01", "walk.foot_lift = -0.01 is out of range"),
                     ("double_support = 0.1", "walk.double_support must be a number"),
                     ('generator = "zmp"', "walk.generator must be one of zmp, froude")):
        key = bad.split(" = ")[0]
        new = {"foot_lift": "foot_lift = -0.01", "double_support": 'double_support = "long"',
               "generator": 'generator = "fast"'}[key]
        broken = text.replace(bad, new)
        line = broken.splitlines().index(next(x for x in broken.splitlines() if x.startswith(new))) + 1
        with pytest.raises(RobotError, match=msg) as e:
            parse_profile(broken, PROFILE)
        assert f":{line}" in str(e.value)
    with pytest.raises(RobotError, match="unknown \\[walk\\] key 'stride'"):
        parse_profile(text.replace("\n[walk]\n", "\n[walk]\nstride = 0.1\n"), PROFILE)
    # [walk.fast] (the profile's last table) takes the same keys, checked the same way
    lines = len(text.splitlines())
    with pytest.raises(RobotError, match=f":{lines + 1}: unknown \\[walk.fast\\] key 'stride'"):
        parse_profile(text + "stride = 0.1\n", PROFILE)
    with pytest.raises(RobotError, match=f":{lines + 1}: walk.fast.foot_lift must be a number"):
        parse_profile(text + 'foot_lift = "high"\n', PROFILE)


# --- the parts ---------------------------------------------------------------------------------------------
def test_preview_gains_solve_the_riccati_equation():
    import scipy.linalg as scipy_linalg   # scikit-image brings scipy: a missing one must fail, not skip
    g = preview_gains(0.01, 0.28)
    c, a, b = g.C, g.A, g.B
    at = np.zeros((4, 4))
    at[0, 0], at[0, 1:], at[1:, 1:] = 1.0, c @ a, a
    bt = np.concatenate([[c @ b], b])
    q = np.zeros((4, 4))
    q[0, 0] = 1.0
    p = scipy_linalg.solve_discrete_are(at, bt[:, None], q, np.array([[1e-7]]))
    np.testing.assert_allclose(g.P, p, rtol=1e-9, atol=1e-9 * np.abs(p).max())
    assert preview_gains(0.01, 0.28) is g                        # computed once per parameter set


def test_preview_tracking_is_kajitas_control_law():
    """The vectorised closed loop gives what the control law gives frame by frame."""
    g = preview_gains(0.01, 0.25, 1.0)
    rng = np.random.default_rng(4)
    ref = np.cumsum(rng.normal(0, 0.002, (400, 2)), axis=0)
    com, _, _, zmp = track(g, ref)
    n = g.horizon
    pad = np.concatenate([ref, np.repeat(ref[-1:], n, 0)])
    x = np.zeros((3, 2))
    x[0] = ref[0]
    s = np.zeros(2)
    for k in range(len(ref)):
        assert np.allclose(x[0], com[k], atol=1e-12)
        s = s + g.C @ x - ref[k]
        u = -g.Gi * s - g.Gx @ x - np.array([g.Gd @ pad[k + 1:k + 1 + n, d] for d in range(2)])
        x = g.A @ x + np.outer(g.B, u)


def test_a_step_in_the_reference_is_anticipated_and_tracked():
    g = preview_gains(0.01, 0.25)
    ref = np.where(np.arange(600) < 300, 0.0, 0.05)
    com, _, _, zmp = track(g, ref[:, None])
    assert com[290, 0] > 0.01                                    # the CoM moves before the ZMP has to
    assert zmp[400, 0] == pytest.approx(0.05, abs=1e-3)          # and the ZMP settles on the new reference


def test_swing_profiles_rest_at_both_ends():
    u = np.linspace(0.0, 1.0, 20001)
    p, h = smooth_trapezoid(u), lift_profile(u)
    assert p[0] == 0.0 and p[-1] == pytest.approx(1.0) and np.all(np.diff(p) >= 0)
    v = np.gradient(p, u)
    assert abs(v[0]) < 1e-3 and abs(v[-1]) < 1e-3 and v.max() == pytest.approx(1 / 0.85, rel=1e-3)
    assert h.max() == pytest.approx(1.0) and h[0] == 0.0 and abs(h[-1]) < 1e-12


def test_the_froude_generator_is_still_there(gait):
    w = gait.walk(duration=4.0, generator="froude", balance=False)
    assert w.clip.meta["generator"] == "retarget.gait.walk"


# --- the human walk's pelvis ---------------------------------------------------------------------------------
def test_the_human_walk_can_keep_its_pelvis_within_human_accelerations():
    from retarget.gait import Determinants, walk
    from retarget.gait.checks import foot_slip, gait_events, swing_clearance
    from retarget.gait.pelvis import HUMAN_PEAK_ACCELERATION, limit_acceleration_below

    # the seed's keyframed height (the bound off); the default walk rounds it (session 5: it is on by default)
    seed = walk(height=1.75, speed=1.3, duration=6.0, rate=100.0,
                determinants=Determinants(max_pelvis_acceleration=None))
    det = Determinants().with_(max_pelvis_acceleration=HUMAN_PEAK_ACCELERATION)
    calm = walk(height=1.75, speed=1.3, duration=6.0, rate=100.0, determinants=det)
    default = walk(height=1.75, speed=1.3, duration=6.0, rate=100.0)
    np.testing.assert_array_equal(default.curves["pelvis"], calm.curves["pelvis"])
    # rounding by lowering alone keeps the bound too, but the planted knee must then bend past 20 deg
    lowered = walk(height=1.75, speed=1.3, duration=6.0, rate=100.0, determinants=det.with_(loading_knee_limit=None))

    def peak(r):
        return float(np.abs(np.gradient(np.gradient(r.curves["pelvis"], 0.01, axis=0), 0.01, axis=0)).max())

    assert peak(seed) > 2 * HUMAN_PEAK_ACCELERATION                 # the seed's keyframed height jolts
    assert peak(calm) <= HUMAN_PEAK_ACCELERATION * 1.001
    assert peak(lowered) <= HUMAN_PEAK_ACCELERATION * 1.001
    y0, y1 = seed.curves["pelvis"][:, 1], calm.curves["pelvis"][:, 1]
    assert y1[200:400].max() - y1[200:400].min() > 0.03 and y1.max() <= y0.max() + 1e-9   # still a gait
    states = {0: calm.curves["l_state"], 1: calm.curves["r_state"]}
    assert foot_slip(calm.clip, states) < 1e-3 and swing_clearance(calm.clip, states, 0.0) >= -1e-9
    knee = {name: np.degrees(gait_events(r, "l")["knee_stance"]) for name, r in
            (("seed", seed), ("calm", calm), ("lowered", lowered))}
    assert np.all((15.0 <= knee["calm"]) & (knee["calm"] <= 20.0))   # the loading response as in the seed
    assert np.all(knee["seed"] <= 20.0) and np.all(knee["lowered"] > 25.0)
    # the limiter itself: below its input, within the bound, and a no-op on a gentle curve
    t = np.arange(500) * 0.01
    v = np.abs(np.sin(3 * t)) * 0.05                                  # |sin|: kinks of unbounded acceleration
    w = limit_acceleration_below(v, 0.01, 3.0)
    assert np.all(w <= v + 1e-15) and np.abs(np.diff(w, 2)).max() / 1e-4 <= 3.0 * 1.001
    gentle = 0.01 * np.sin(t)
    np.testing.assert_allclose(limit_acceleration_below(gentle, 0.01, 3.0), gentle, atol=1e-12)


def test_a_walk_needing_more_torque_than_the_servos_have_is_slowed_or_refused(tmp_path):
    # the same body on XL430-W250s (1.5 N m stall): its crouched stance knee needs ~1.2 N m, over 0.8 of that
    weak = tmp_path / "weak.toml"
    weak.write_text(PROFILE.read_text().replace("xm430-w350", "xl430-w250"))
    with pytest.raises(RetargetError, match=r"needs \d\.\d\d.*actuator [lr]_knee.*stronger servos"):
        RobotGait(load_profile(weak)).walk(speed=0.1, duration=8.0)
    # the walk as its [walk] settings plan it (the generator's torque handling; [walk.fast] is another test's)
    as_set = RobotGait(walk_as_set(load_profile(PROFILE)))
    # a walk the weight does not bind but the rotors' inertia does: slowed further for a lower share
    share = tmp_path / "share.toml"
    share.write_text(PROFILE.read_text().replace("\n[walk]\n", "\n[walk]\ntorque_share = 0.6\n"))
    low = RobotGait(walk_as_set(load_profile(share))).walk(speed=0.2, duration=12.0)
    assert any("torque" in n for n in low.notes)
    # (slower, not necessarily at a lower cadence: a slowed walk may take longer steps at a lower cadence)
    assert low.result.timing.speed_mps < as_set.walk(speed=0.2, duration=12.0).result.timing.speed_mps
    # on the shipped XM430s a fast walk is slowed for torque, with a note, and what it asks stays in the share
    rw = as_set.walk(speed=0.3, duration=8.0)
    assert any("torque" in n and "lowered" in n for n in rw.notes)
    assert rw.balance["servo_load"][1] <= 1.0


def test_the_default_human_walk_keeps_its_zmp_nearer_the_feet():
    from retarget.gait import Determinants, walk
    from retarget.gait.checks import walk_summary

    # session 4's walk: the seed's pelvis height, a knee that straightens in terminal swing, a steady pelvis
    old = Determinants(max_pelvis_acceleration=None, terminal_swing_knee_flexion=0.0, pelvis_surge=0.0)
    margin = {name: walk_summary(walk(height=1.75, speed=1.3, duration=6.0, determinants=det))["min_zmp_margin_m"]
              for name, det in (("old", old), ("default", None), ("no_surge", Determinants(pelvis_surge=0.0)),
                                ("straight_swing", Determinants(terminal_swing_knee_flexion=0.0)))}
    assert margin["old"] < -0.95                                  # about a metre off the feet
    assert margin["default"] > -0.7 and margin["default"] > 0.65 * margin["old"]
    # each of the two takes its share: the trunk giving way to the legs, and no knee cusp before the strike
    assert margin["no_surge"] < margin["default"] - 0.1 and margin["straight_swing"] < margin["default"] - 0.1


def test_the_pelvis_gives_way_to_the_swinging_legs_within_the_bound():
    from retarget.gait import Determinants, walk
    from retarget.gait.pelvis import HUMAN_PEAK_ACCELERATION

    steady = walk(height=1.75, speed=1.3, duration=6.0, determinants=Determinants(pelvis_surge=0.0))
    surging = walk(height=1.75, speed=1.3, duration=6.0)
    z0, z1 = steady.curves["pelvis_distance"], surging.curves["pelvis_distance"]
    shift = z1 - z0
    assert 0.005 < np.abs(shift).max() < 0.05                     # centimetres, not a lurch
    assert abs(shift[0]) < 1e-9 and abs(shift[-1]) < 1e-9         # standing at both ends
    acc = np.gradient(np.gradient(surging.curves["pelvis"], 0.01, axis=0), 0.01, axis=0)
    assert np.abs(acc).max() <= HUMAN_PEAK_ACCELERATION * 1.001   # forward, sideways and vertical
    assert np.abs(acc[:, 2]).max() > 2.0                          # and the forward share is used


def test_the_band_smoother_keeps_inside_its_band_and_within_the_bound():
    from retarget.gait.banded import solve_pentadiagonal
    from retarget.gait.pelvis import smooth_in_band

    rng = np.random.default_rng(3)
    n = 40
    d, e, f = 6.0 + rng.random(n), -2.0 + 0.1 * rng.random(n - 1), 0.5 + 0.1 * rng.random(n - 2)
    a = np.diag(d) + np.diag(e, 1) + np.diag(e, -1) + np.diag(f, 2) + np.diag(f, -2)
    b = rng.random(n)
    np.testing.assert_allclose(solve_pentadiagonal(d, e, f, b), np.linalg.solve(a, b), rtol=1e-10, atol=1e-12)
    # a V-shaped ceiling (two compass arcs meeting) over a floor 12 mm below it: the curve rounds the V's bottom
    # within the bound where the band has room for it (a parabola of 3 m/s^2 under slopes of 0.2 m/s dips 6.7 mm)
    t = np.arange(300) * 0.01
    for slope, feasible in ((0.2, True), (0.5, False)):
        hi = 0.8 - slope * np.abs(t - 1.5) + 0.1 * (t - 1.5) ** 2
        lo = hi - 0.012
        lo[:100] = -np.inf                                # no floor over the first second
        y = smooth_in_band(np.minimum(hi, 0.8), lo, hi, 0.01, 3.0)
        assert np.all(y <= hi + 1e-9) and np.all(y >= lo - 1e-9)   # the band holds either way (the knee wins)
        peak = np.abs(np.diff(y, 2)).max() / 1e-4
        assert (peak <= 3.0 * 1.001) == feasible
