from robot.profile import load_profile


def test_ik_solves_a_reachable_target_exactly(cli):
    r = cli("ik", "l_arm", "0.1", "-0.4", "0.2", "--json")
    assert r.code == 0, r.err
    out = r.json()
    assert out["reached"] and out["limits_ok"] and out["error_m"] < 1e-9
    assert out["angles_rad"]["l_elbow"][0] < -0.5  # the elbow bends (elbow flexion is -x)


def test_ik_on_a_robot_profile_gives_servo_angles_inside_their_limits(cli):
    r = cli("ik", "r_leg", "0", "-0.2", "0.05", "--profile", "profiles/sim_humanoid.toml", "--json")
    assert r.code == 0, r.err
    out = r.json()
    p = load_profile("profiles/sim_humanoid.toml")
    assert set(out["actuators_rad"]) == {"r_hip_yaw", "r_hip_roll", "r_hip_pitch", "r_knee", "r_ankle_pitch",
                                         "r_ankle_roll"}
    for name, v in out["actuators_rad"].items():
        a = p.actuator(name)
        assert a.lower - 1e-9 <= v <= a.upper + 1e-9
    assert out["error_m"] < 1e-9


def test_ik_flags_an_unreachable_target_and_rejects_unknown_limbs(cli):
    out = cli("ik", "l_leg", "0", "-2", "0", "--json").json()
    assert not out["reached"] and out["miss_m"] > 1.0
    r = cli("ik", "l_tail", "0", "0", "0")
    assert r.code == 2 and "unknown limb 'l_tail'" in r.err
