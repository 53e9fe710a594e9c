"""Locomotion parameters to timing: seed eqs. 7.16-7.21 with REFERENCE's units and worked example."""
import pytest

from retarget import RetargetError
from retarget.gait import timing
from retarget.gait.params import run_timing


def test_worked_example_110_steps_per_minute_at_1_75_m():
    g = timing(1.75, cadence=110)
    assert g.step_length_m == pytest.approx(0.77, abs=0.005)
    assert g.speed_mps == pytest.approx(1.41, abs=0.005)
    assert g.t_cycle_s == pytest.approx(1.09, abs=0.005)
    assert g.double_support_fraction == pytest.approx(0.23, abs=0.005)
    assert g.stance_fraction == pytest.approx(0.615, abs=0.001)
    assert g.t_stance_s == pytest.approx(g.t_step_s + g.t_ds_s)
    assert g.t_swing_s == pytest.approx(g.t_step_s - g.t_ds_s)


@pytest.mark.parametrize("given", ["speed", "step_length", "cadence"])
def test_any_one_parameter_gives_the_same_gait(given):
    ref = timing(1.8, cadence=104.0)
    value = {"speed": ref.speed_mps, "step_length": ref.step_length_m, "cadence": ref.cadence_spm}[given]
    g = timing(1.8, **{given: value})
    assert g.cadence_spm == pytest.approx(104.0)
    assert g.step_length_m == pytest.approx(ref.step_length_m)
    assert g.speed_mps == pytest.approx(ref.speed_mps)


def test_double_support_may_be_overridden():
    g = timing(1.75, cadence=110, t_ds=0.2)
    assert g.t_ds_s == 0.2
    assert g.stance_fraction == pytest.approx((g.t_step_s + 0.2) / g.t_cycle_s)


def test_a_taller_body_takes_longer_steps_at_the_same_cadence():
    assert timing(1.9, cadence=100).step_length_m > timing(1.6, cadence=100).step_length_m


@pytest.mark.parametrize("kw, match", [
    (dict(speed=1.2, cadence=100), "one of speed"),
    (dict(cadence=190), "steps/min"),
    (dict(speed=-1.0), "positive"),
    (dict(cadence=110, t_ds=0.6), "double support"),
])
def test_impossible_walks_are_refused_with_a_reason(kw, match):
    with pytest.raises(RetargetError, match=match):
        timing(1.75, **kw)


def test_a_run_has_a_flight_phase():
    g = run_timing(1.75, speed=3.5)
    assert g.t_stance_s < g.t_step_s  # each foot is down less than half a cycle: both feet are up between steps
    assert g.t_ds_s < 0
    assert g.speed_mps == pytest.approx(3.5)
    assert g.step_length_m == pytest.approx(3.5 * 60 / g.cadence_spm)
