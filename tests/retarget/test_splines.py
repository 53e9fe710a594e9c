"""Cardinal and Kochanek-Bartels splines, arc-length tables (seed 7.3.4, 7.4.1, eqs. 7.13-7.15)."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from retarget import RetargetError
from retarget.splines import ArcLength, cardinal, cardinal_keys, cardinal_matrix, kochanek_bartels

PTS = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 3.0], [4.0, 0.0], [6.0, 1.0]])


def test_cardinal_passes_through_its_control_points():
    u = np.arange(len(PTS), dtype=float)
    np.testing.assert_allclose(cardinal(PTS, u, tension=0.3), PTS, atol=1e-12)


@pytest.mark.parametrize("tension", [-0.5, 0.0, 0.5])
def test_cardinal_tangent_is_eq_7_13(tension):
    """P'(0) = (1 - t)/2 (p_{k+1} - p_{k-1}) at an interior control point."""
    h = 1e-6
    for k in (1, 2, 3):
        d = (cardinal(PTS, np.array([k + h]), tension) - cardinal(PTS, np.array([k - h]), tension))[0] / (2 * h)
        np.testing.assert_allclose(d, 0.5 * (1 - tension) * (PTS[k + 1] - PTS[k - 1]), atol=1e-5)


def test_cardinal_matrix_is_eq_7_15_and_a_partition_of_unity():
    m = cardinal_matrix(0.0)
    s = 0.5
    np.testing.assert_allclose(m, [[-s, 2 - s, s - 2, s], [2 * s, s - 3, 3 - 2 * s, -s], [-s, 0, s, 0], [0, 1, 0, 0]])
    u = np.linspace(0, 1, 11)
    basis = np.stack([u ** 3, u ** 2, u, np.ones_like(u)], -1) @ cardinal_matrix(0.7)
    np.testing.assert_allclose(basis.sum(axis=1), 1.0, atol=1e-12)


def test_tension_one_stops_at_every_point():
    h = 1e-6
    d = (cardinal(PTS, np.array([2 + h]), 1.0) - cardinal(PTS, np.array([2 - h]), 1.0))[0] / (2 * h)
    np.testing.assert_allclose(d, 0.0, atol=1e-5)


def test_a_batch_of_curves_evaluates_like_each_curve():
    b = np.stack([PTS, PTS[::-1] * 2.0])
    u = np.array([[0.5, 1.7, 3.2], [0.1, 2.5, 4.0]])
    out = cardinal(b, u, 0.2)
    for i in range(2):
        np.testing.assert_allclose(out[i], cardinal(b[i], u[i], 0.2), atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.05, 3.0), min_size=3, max_size=7), st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1),
       st.integers(0, 2 ** 31 - 1))
def test_kochanek_bartels_interpolates_its_keys(gaps, tension, continuity, bias, seed):
    times = np.concatenate([[0.0], np.cumsum(gaps)])
    vals = np.random.default_rng(seed).normal(size=(len(times), 2))
    out = kochanek_bartels(times, vals, times, tension, continuity, bias)
    np.testing.assert_allclose(out, vals, atol=1e-9)


def test_kochanek_bartels_with_zero_tcb_is_catmull_rom_on_uniform_keys():
    times = np.arange(len(PTS), dtype=float)
    t = np.linspace(0, 4, 41)
    np.testing.assert_allclose(kochanek_bartels(times, PTS, t), cardinal(PTS, t, 0.0), atol=1e-12)


def test_continuity_minus_one_gives_straight_segments():
    times = np.array([0.0, 1.0, 2.0, 4.0])
    vals = np.array([0.0, 1.0, -1.0, 3.0])
    t = np.linspace(0, 4, 81)
    np.testing.assert_allclose(kochanek_bartels(times, vals, t, continuity=-1.0), np.interp(t, times, vals),
                               atol=1e-12)


def test_bias_leans_the_tangent_towards_one_side():
    times = np.array([0.0, 1.0, 2.0])
    vals = np.array([0.0, 1.0, 1.0])  # rising into the middle key, flat out of it
    rate = lambda b: kochanek_bartels(times, vals, np.array([1.0]), bias=b, derivative=1)[0]  # noqa: E731
    assert rate(1.0) > rate(0.0) > rate(-1.0)  # positive bias follows the incoming (rising) chord
    np.testing.assert_allclose(rate(-1.0), 0.0, atol=1e-12)


def test_derivatives_match_finite_differences():
    times = np.array([0.0, 0.4, 1.5, 2.0, 3.1])
    vals = np.array([0.0, 1.0, 0.3, 0.9, 0.2])
    t = np.linspace(0.05, 3.0, 60)
    h = 1e-5
    v1 = kochanek_bartels(times, vals, t, 0.2, 0.0, -0.3, derivative=1)  # continuity 0: C1 at the keys
    kb = lambda x: kochanek_bartels(times, vals, x, 0.2, 0.0, -0.3)  # noqa: E731
    fd = (kb(t + h) - kb(t - h)) / (2 * h)
    np.testing.assert_allclose(v1, fd, atol=1e-4)


def test_zero_end_tangents_start_and_stop_at_rest():
    times = np.array([0.0, 1.0, 2.0])
    v = kochanek_bartels(times, np.array([0.0, 1.0, 2.0]), np.array([0.0, 2.0]), end_tangent="zero", derivative=1)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)


def test_cardinal_keys_through_uneven_keys():
    times = np.array([0.0, 0.3, 1.0, 2.5])
    vals = np.array([1.0, -1.0, 2.0, 0.0])
    np.testing.assert_allclose(cardinal_keys(times, vals, times, 0.5), vals, atol=1e-12)


def test_bad_keys_are_refused():
    with pytest.raises(RetargetError, match="strictly increasing"):
        kochanek_bartels([0.0, 1.0, 1.0], [0, 1, 2], [0.5])
    with pytest.raises(RetargetError, match="at least 2"):
        cardinal(np.zeros((1, 3)), [0.0])


def test_arc_length_of_a_circle_and_even_steps_along_it():
    ang = np.linspace(0, np.pi / 2, 9)
    pts = np.stack([np.cos(ang), np.sin(ang)], -1) * 2.0  # quarter circle, radius 2
    table = ArcLength(lambda u: cardinal(pts, u), 0.0, 8.0, samples=200)
    assert table.length == pytest.approx(np.pi, rel=2e-3)
    d = np.linspace(0, float(table.length), 11)
    p = cardinal(pts, table.parameter(d))
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    np.testing.assert_allclose(steps, steps.mean(), rtol=5e-3)  # equal distances give equal steps


def test_arc_length_tables_in_a_batch():
    b = np.stack([PTS, PTS * 3.0])
    table = ArcLength(lambda u: cardinal(b, u), 0.0, 4.0, samples=100, batch=2)
    assert table.length[1] == pytest.approx(3 * table.length[0], rel=1e-9)
    u = table.parameter(np.stack([0.5 * table.length[0] * np.ones(1), 0.5 * table.length[1] * np.ones(1)]))
    assert u[0, 0] == pytest.approx(u[1, 0], abs=1e-9)
