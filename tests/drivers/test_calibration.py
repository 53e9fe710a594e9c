"""Calibration's tick math: ticks <-> radians across the 0/4095 seam, range capture, moving the seam."""
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drivers import BusError
from drivers.calibration import CalibrationError, CalibrationTable, JointCalibration, capture_range, centre_seam

PROFILES = Path(__file__).resolve().parents[2] / "profiles"


def test_uncalibrated_servo_reads_zero_at_2048_and_quarter_turn_at_3072():
    t = CalibrationTable([JointCalibration(zero=2048)])
    assert np.allclose(t.to_radians([[2048], [3072], [1024]])[:, 0], [0, math.pi / 2, -math.pi / 2])


def test_travel_across_the_seam_is_continuous():
    # The joint runs from reading 3900 up through 4095, 0, to 300; zero at 4000.
    c = JointCalibration(zero=4000, range_min=3900, range_max=300)
    assert c.crosses_seam
    t = CalibrationTable([c])
    ticks = np.array([3900, 4000, 4095, 0, 1, 300])[:, None]
    a = t.to_radians(ticks)[:, 0]
    assert np.all(np.diff(a) > 0), a  # no jump of a full turn at the seam
    assert a[1] == 0 and np.isclose(a[3] - a[2], math.tau / 4096)
    assert np.array_equal(t.to_ticks(a[:, None])[:, 0], ticks[:, 0])


def test_reversed_direction_inverts_the_angle():
    t = CalibrationTable([JointCalibration(zero=2048, direction=-1)])
    assert np.isclose(t.to_radians([[2048 + 512]])[0, 0], -math.pi / 4)
    assert t.to_ticks([[math.pi / 4]])[0, 0] == 2048 - 512


def test_multi_turn_readings_are_linear():
    c = JointCalibration(zero=-5000, range_min=-20000, range_max=20000, wraps_at=0)
    t = CalibrationTable([c])
    assert np.isclose(t.to_radians([[-5000 + 3 * 4096]])[0, 0], 3 * math.tau)
    assert t.to_ticks([[-2 * math.tau]])[0, 0] == -5000 - 2 * 4096


@settings(max_examples=200, deadline=None)
@given(zero=st.integers(0, 4095), lo=st.integers(0, 4095), span=st.integers(10, 4000), d=st.sampled_from([1, -1]),
       frac=st.floats(0, 1))
def test_ticks_radians_round_trip_over_the_travel(zero, lo, span, d, frac):
    c = JointCalibration(zero=zero, direction=d, range_min=lo, range_max=(lo + span) % 4096)
    t = CalibrationTable([c])
    tick = (lo + int(frac * span)) % 4096
    a = t.to_radians([[tick]])
    assert t.to_ticks(a)[0, 0] == tick
    lo_a, hi_a = c.angles()
    assert lo_a - 1e-9 <= a[0, 0] <= hi_a + 1e-9
    assert np.isclose(hi_a - lo_a, span * math.tau / 4096)


def test_batch_conversion_keeps_each_actuator_apart():
    t = CalibrationTable([JointCalibration(zero=2048), JointCalibration(zero=1000, direction=-1),
                          JointCalibration(zero=512, ticks_per_rev=1228.8, wraps_at=0, range_min=0, range_max=1023)])
    frames = np.array([[2048, 1000, 512], [3072, 0, 1023]])
    a = t.to_radians(frames)
    assert a.shape == (2, 3)
    assert np.allclose(a[0], 0)
    assert np.allclose(a[1], [math.pi / 2, 1000 * math.tau / 4096, math.radians(150 * 511 / 512)])
    assert np.array_equal(t.to_ticks(a), frames)


def test_capture_range_follows_a_sweep_through_the_seam():
    sweep = np.array([4000, 4050, 4095, 20, 200, 150, 3990, 3950, 4010])[:, None]
    lo, hi = capture_range(np.hstack([sweep, np.full_like(sweep, 100) + np.arange(9)[:, None]]))
    assert lo.tolist() == [3950, 100] and hi.tolist() == [200, 108]


def test_capture_range_refuses_a_full_turn():
    sweep = np.arange(0, 4096 * 2, 500)[:, None] % 4096
    with pytest.raises(CalibrationError, match="full revolution"):
        capture_range(sweep)


@pytest.mark.parametrize("sign", [1, -1])
def test_centre_seam_moves_the_seam_out_of_the_travel(sign):
    c = JointCalibration(zero=4000, range_min=3900, range_max=300)
    m = centre_seam(c, offset_sign=sign)
    assert not m.crosses_seam
    assert (m.range_min + m.range_max) / 2 == pytest.approx(2048, abs=1)
    # a reading of the same physical pose maps to the same angle before and after
    actual = np.array([[3950], [10], [250]])
    new_reading = (actual + sign * m.homing_offset) % 4096
    assert np.allclose(CalibrationTable([c]).to_radians(actual), CalibrationTable([m]).to_radians(new_reading))


def test_centre_seam_offset_fits_the_sts_register_even_half_a_turn_away():
    m = centre_seam(JointCalibration(zero=0, range_min=4000, range_max=96), offset_sign=-1)
    assert abs(m.homing_offset) <= 2047 and not m.crosses_seam
