"""`marionette can-motor {read,zero,move}` against simulated MIT-mode motors on the python-can virtual bus."""
import itertools
import os
import signal

import pytest

from drivers.can import unpack_command
from drivers.can.sim import SimMitBus
from drivers.can.vendors import ENTER, EXIT, ZERO, vendor
from robot.mit_group import MitGroup

MODEL = "damiao-dm4310"
ROW = vendor(MODEL)
_n = itertools.count()


@pytest.fixture
def channel(request):
    return f"can-motor-{request.node.name}-{next(_n)}"


@pytest.fixture
def sim(channel):
    """Motors 3 and 4 at 0.3 rad; ``sim.frames[id]`` is every frame each one received, in order."""
    with SimMitBus("virtual", channel, MODEL, [3, 4], positions={3: 0.3, 4: 0.3}) as s:
        s.frames = {i: [] for i in s.motors}
        for i, m in s.motors.items():
            m.handle = (lambda handle, seen: lambda data: (seen.append(bytes(data)), handle(data))[1])(
                m.handle, s.frames[i])
        yield s


def bus_args(channel, *rest):
    return ["--can-interface", "virtual", "--can-channel", channel, "--vendor", MODEL, *rest]


def commands(frames):
    return [unpack_command(ROW, f) for f in frames if f not in (ENTER, EXIT, ZERO) and len(f) == 8]


def test_read_gives_the_state_in_si_units_and_does_not_enable(cli, sim, channel):
    r = cli("can-motor", "read", 3, *bus_args(channel), "--json")
    assert r.code == 0, r.err
    state = r.json()
    assert state["id"] == 3 and state["position"] == pytest.approx(0.3, abs=1e-3)
    assert state["velocity"] == pytest.approx(0.0, abs=0.02) and state["torque"] == pytest.approx(0.0, abs=0.01)
    assert state["t_mos"] == 25 and state["t_rotor"] == 25
    assert state["error_code"] == 0 and state["error"] == "disabled" and state["fault"] is False
    assert sim.frames[3] == [EXIT] and sim.frames[4] == []
    assert not sim.motors[3].enabled


def test_read_of_a_motor_left_in_motor_mode_turns_it_off(cli, sim, channel):
    sim.motors[3].enabled = True
    r = cli("can-motor", "read", 3, *bus_args(channel))
    assert r.code == 0, r.err
    assert "+0.3" in r.out and "rad/s" in r.out and "N*m" in r.out and "disabled (code 0x0)" in r.out
    assert not sim.motors[3].enabled


def test_read_names_a_fault(cli, sim, channel):
    sim.motors[4].trip("over_temp")
    state = cli("can-motor", "read", 4, *bus_args(channel), "--json").json()
    assert state["error"] == "over-temp" and state["error_code"] == 0xC and state["fault"] is True


def test_zero_without_yes_is_refused_and_sends_nothing(cli, sim, channel):
    r = cli("can-motor", "zero", 3, *bus_args(channel))
    assert r.code == 2 and "--yes" in r.err and r.err.count("\n") == 1
    assert sim.frames[3] == [] and sim.motors[3].position == pytest.approx(0.3)


def test_zero_with_yes_moves_the_origin_torque_off(cli, sim, channel):
    shaft = sim.motors[3].shaft
    r = cli("can-motor", "zero", 3, *bus_args(channel), "--yes", "--json")
    assert r.code == 0, r.err
    assert r.json()["position"] == pytest.approx(0.0, abs=1e-3)
    assert sim.frames[3] == [EXIT, ZERO] and sim.motors[3].zero == shaft and not sim.motors[3].enabled


def test_move_ramps_to_the_goal_holds_and_ends_torque_off(cli, sim, channel):
    r = cli("can-motor", "move", 3, "--to", -0.2, "--lower", -1, "--upper", 1, "--max-velocity", 2, "--hold", 0.5,
            *bus_args(channel), "--json")
    assert r.code == 0, r.err
    out = r.json()
    assert out["goal"] == -0.2 and out["position"] == pytest.approx(-0.2, abs=0.02)
    assert out["error"] == "disabled" and not sim.motors[3].enabled
    frames = sim.frames[3]
    assert ENTER in frames and frames[-1] == EXIT and sim.frames[4] == []
    goals = [c.p for c in commands(frames)]
    # from the present position down to the goal, never back, never past it; with the gains asked for
    assert goals[0] == pytest.approx(0.3, abs=1e-3) and goals[-1] == pytest.approx(-0.2, abs=1e-3)
    assert all(b <= a + 1e-3 for a, b in zip(goals, goals[1:])) and min(goals) >= -0.2 - 1e-3
    assert all(c.kp == pytest.approx(10.0, abs=0.2) and c.kd == pytest.approx(1.0, abs=0.01)
               for c in commands(frames)[1:])
    # v and t are zero to within one step of their 12-bit fields
    assert all(c.v == pytest.approx(0.0, abs=0.015) and c.t == pytest.approx(0.0, abs=0.01) for c in commands(frames))


def _fail_on_call(monkeypatch, n, action):
    send, calls = MitGroup.send, itertools.count(1)

    def failing(self, goal):
        if next(calls) == n:
            action()
        return send(self, goal)
    monkeypatch.setattr(MitGroup, "send", failing)


def _raise(exc):
    def action():
        raise exc
    return action


@pytest.mark.parametrize("action, code, needle", [
    (_raise(RuntimeError("injected bus failure")), 2, "injected bus failure"),
    (_raise(KeyboardInterrupt()), 130, "interrupted (Ctrl-C)"),
    (lambda: os.kill(os.getpid(), signal.SIGTERM), 130, "interrupted (SIGTERM)"),
])
def test_move_ends_torque_off_on_every_way_out(cli, sim, channel, monkeypatch, action, code, needle):
    _fail_on_call(monkeypatch, 5, action)
    r = cli("can-motor", "move", 3, "--to", 0.8, "--lower", -1, "--upper", 1, "--max-velocity", 0.5,
            *bus_args(channel))
    assert r.code == code and needle in r.err
    assert not sim.motors[3].enabled and sim.frames[3][-1] == EXIT
    assert max(c.p for c in commands(sim.frames[3])) < 0.8      # stopped mid-ramp, before the goal


def test_move_refuses_a_motor_outside_the_limits_given(cli, sim, channel):
    r = cli("can-motor", "move", 3, "--to", 0.0, "--lower", -0.1, "--upper", 0.1, *bus_args(channel))
    assert r.code == 2 and "is at +0.3000 rad, outside --lower/--upper" in r.err
    assert ENTER not in sim.frames[3] and not sim.motors[3].enabled


MOVE = ["--to", 0.2, "--lower", -1, "--upper", 1]


@pytest.mark.parametrize("args, needle", [
    (["read", 3, "--can-interface", "virtual", "--vendor", "damiao-dm9999"], "unknown CAN motor 'damiao-dm9999'"),
    (["move", 3, *MOVE, "--can-interface", "virtual", "--vendor", "damiao-dm9999"], "unknown CAN motor"),
    (["read", 3, "--can-interface", "nosuch", "--vendor", MODEL], "unknown CAN interface 'nosuch'"),
    (["read", 3, "--can-interface", "gs_usb", "--vendor", MODEL], "needs `pip install gs_usb`"),
    (["move", 3, *MOVE, "--can-interface", "gs_usb", "--vendor", MODEL], "needs `pip install gs_usb`"),
    (["read", 3, "--can-interface", "slcan", "--can-channel", "/dev/no-such-adapter", "--vendor", MODEL],
     "channel '/dev/no-such-adapter' could not be opened"),
    (["zero", 3, "--yes", "--can-interface", "slcan", "--can-channel", "/dev/no-such-adapter", "--vendor", MODEL],
     "could not be opened"),
    (["read", 0, "--can-interface", "virtual", "--vendor", MODEL], "CAN id 0 is outside damiao-dm4310's range"),
    (["read", 1920, "--can-interface", "virtual", "--vendor", MODEL], "range 1..0x77f"),
    (["zero", 2048, "--yes", "--can-interface", "virtual", "--vendor", MODEL], "CAN id 2048 is outside"),
    (["move", 4000, *MOVE, "--can-interface", "virtual", "--vendor", MODEL], "CAN id 4000 is outside"),
    (["move", 3, "--to", 1.5, "--lower", -1, "--upper", 1, "--can-interface", "virtual", "--vendor", MODEL],
     "--to 1.5 rad is outside --lower/--upper -1..1"),
    (["move", 3, "--to", 0.2, "--lower", 1, "--upper", -1, "--can-interface", "virtual", "--vendor", MODEL],
     "--lower 1 must be below --upper -1"),
    (["move", 3, "--to", 13, "--lower", -1, "--upper", 14, "--can-interface", "virtual", "--vendor", MODEL],
     "--to 13 is outside damiao-dm4310's range -12.5..12.5"),
    (["move", 3, *MOVE, "--kp", 600, "--can-interface", "virtual", "--vendor", MODEL], "--kp 600 is outside"),
    (["move", 3, *MOVE, "--kd", 6, "--can-interface", "virtual", "--vendor", MODEL], "--kd 6 is outside"),
    (["move", 3, *MOVE, "--max-velocity", 31, "--can-interface", "virtual", "--vendor", MODEL],
     "--max-velocity 31 is outside damiao-dm4310's range -30..30"),
    (["move", 3, *MOVE, "--hold", "nan", "--can-interface", "virtual", "--vendor", MODEL], "--hold"),
    (["move", 3, "--lower", -1, "--upper", 1, "--can-interface", "virtual", "--vendor", MODEL], "--to"),
    (["move", 3, "--to", 0.2, "--can-interface", "virtual", "--vendor", MODEL], "--lower"),
    (["read", 3, "--can-interface", "virtual"], "--vendor"),
])
def test_bad_arguments_are_one_line_exit_2_and_nothing_sent(cli, sim, channel, args, needle):
    if "--can-channel" not in args:
        args = [*args, "--can-channel", channel]    # the simulated motors' bus: a command that got through is seen
    r = cli("can-motor", *args)
    assert r.code == 2 and needle in r.err and r.err.count("\n") == 1, r.err
    assert sim.frames == {3: [], 4: []} and not any(m.enabled for m in sim.motors.values())


def test_move_of_a_motor_that_does_not_answer_enables_nothing(cli, sim, channel):
    r = cli("can-motor", "move", 5, *MOVE, *bus_args(channel))
    assert r.code == 2 and "no reply from motor 5" in r.err and r.err.count("\n") == 1
    assert sim.frames == {3: [], 4: []}
