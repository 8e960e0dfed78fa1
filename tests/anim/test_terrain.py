"""animkit.anim.terrain (height fields) and animkit.anim.stance (when a foot is down), hand-computed."""

from __future__ import annotations

import numpy as np
import pytest

from animkit.anim.stance import (
    Stance,
    contact_edges,
    detect_stance,
    ground_velocity,
    hysteresis,
    ramp_weights,
    smoothstep,
)
from animkit.anim.terrain import Terrain

# -- terrain --------------------------------------------------------------------------------------


def test_grid_heights_are_bilinear_and_clamped():
    """Heights [[0, 1], [2, 3]] over the unit square: the plane y = x + 2 z."""
    t = Terrain(np.array([[0.0, 1.0], [2.0, 3.0]]), (0.0, 1.0, 0.0, 1.0))
    np.testing.assert_allclose(t.height([0.5, 0.25, 1.0, 0.0], [0.5, 0.0, 1.0, 0.75]), [1.5, 0.25, 3.0, 1.5])
    np.testing.assert_allclose(t.height([-5.0, 5.0], [0.0, 5.0]), [0.0, 3.0])  # the border continues
    np.testing.assert_allclose(t.normal(0.3, 0.6), np.array([-1.0, 1.0, -2.0]) / np.sqrt(6.0), atol=1e-12)
    ground, normal = t.under(np.array([[0.5, 7.0, 0.5], [0.0, -1.0, 1.0]]))
    np.testing.assert_allclose(ground, [[0.5, 1.5, 0.5], [0.0, 2.0, 1.0]])
    np.testing.assert_allclose(normal[1], np.array([-1.0, 1.0, -2.0]) / np.sqrt(6.0), atol=1e-12)


def test_grid_rows_are_z_and_columns_are_x():
    heights = np.zeros((3, 5))
    heights[2, 4] = 1.0  # the corner (x = xmax, z = zmax)
    t = Terrain(heights, (-2.0, 2.0, 0.0, 1.0))
    assert t.height(2.0, 1.0) == pytest.approx(1.0)
    assert t.height(1.5, 0.75) == pytest.approx(0.25)  # half-way to the corner in both directions
    assert t.height(-2.0, 1.0) == pytest.approx(0.0)


def test_normals_interpolate_between_grid_points():
    """A ridge: the normals of the grid points (central differences) blend across the cell."""
    t = Terrain(np.array([[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]]), (0.0, 2.0, 0.0, 1.0))
    np.testing.assert_allclose(t.normal(1.0, 0.5), [0.0, 1.0, 0.0], atol=1e-12)  # the ridge top: slope 0
    left = np.array([-1.0, 1.0, 0.0]) / np.sqrt(2.0)  # one-sided slope +1 at x = 0
    np.testing.assert_allclose(t.normal(0.0, 0.2), left, atol=1e-12)
    half = (left + [0.0, 1.0, 0.0]) / np.linalg.norm(left + [0.0, 1.0, 0.0])
    np.testing.assert_allclose(t.normal(0.5, 0.9), half, atol=1e-12)


def test_function_terrain_and_its_grid():
    def slope(x, z):
        return 0.1 * x - 0.3 * z + 1.0

    t = Terrain.from_function(slope)
    assert t.height(2.0, 1.0) == pytest.approx(0.9)
    np.testing.assert_allclose(t.normal([0.0, 3.0], [0.0, -1.0]), np.tile(np.array([-0.1, 1.0, 0.3]) / np.sqrt(1.1), (2, 1)),
                               atol=1e-9)
    grid = t.sample_grid((4, 6), (-1.0, 1.0, -2.0, 2.0))
    assert grid.heights.shape == (4, 6) and grid.extent == (-1.0, 1.0, -2.0, 2.0)
    x, z = np.random.default_rng(0).uniform(-1, 1, (2, 50)) * [[1.0], [2.0]]
    np.testing.assert_allclose(grid.height(x, z), slope(x, z), atol=1e-12)  # bilinear reproduces a plane
    with pytest.raises(ValueError, match="extent"):
        t.sample_grid((4, 4))


def test_terrain_preconditions():
    with pytest.raises(ValueError, match=r"\(H, W\) with H, W >= 2"):
        Terrain(np.zeros((1, 4)), (0, 1, 0, 1))
    with pytest.raises(ValueError, match="needs its extent"):
        Terrain(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="xmax > xmin"):
        Terrain(np.zeros((2, 2)), (1, 0, 0, 1))
    with pytest.raises(ValueError, match="finite"):
        Terrain(np.array([[0.0, np.nan], [0.0, 0.0]]), (0, 1, 0, 1))


# -- stance ---------------------------------------------------------------------------------------


def test_hysteresis_holds_between_thresholds():
    on = np.array([0, 1, 0, 0, 0, 0, 1, 0], bool)[:, None]
    off = np.array([1, 0, 0, 0, 1, 0, 0, 0], bool)[:, None]
    np.testing.assert_array_equal(hysteresis(on, off, loop=False)[:, 0], [0, 1, 1, 1, 0, 0, 1, 1])
    # a loop starts from the state its end left: on at the last sample carries round to the first
    on = np.array([0, 0, 0, 1], bool)[:, None]
    off = np.array([0, 1, 0, 0], bool)[:, None]
    np.testing.assert_array_equal(hysteresis(on, off, loop=True)[:, 0], [1, 0, 0, 1])


def test_ramp_weights_ease_in_before_and_out_after():
    times = np.arange(21) * 0.01
    contact = np.zeros((21, 1), bool)
    contact[5:11] = True  # down from 0.05 s to 0.10 s
    w = ramp_weights(contact, times, 0.05, None)[:, 0]
    np.testing.assert_allclose(w[5:11], 1.0)
    np.testing.assert_allclose(w[[0, 15, 20]], 0.0, atol=1e-12)
    assert w[2] == pytest.approx(smoothstep(0.4)) == pytest.approx(0.352)  # 0.03 s before: 1 - 0.03 / 0.05
    assert w[13] == pytest.approx(smoothstep(0.4))
    # a loop wraps: contact at the last samples eases in the first ones
    contact = np.zeros((20, 1), bool)
    contact[18:] = True
    w = ramp_weights(contact, times[:20], 0.05, 0.2)[:, 0]
    assert w[0] == pytest.approx(smoothstep(0.8)) == pytest.approx(0.896)  # 0.01 s after the sample at 0.19 s
    np.testing.assert_allclose(contact_edges(contact, times[:20], 0.2)[:6], [-0.4, -0.23, -0.22, -0.21, -0.2, -0.03])


def treadmill(speed: float = 1.2) -> tuple[np.ndarray, np.ndarray]:
    """A foot that goes back at ``speed`` on the floor for 0.6 s and swings forward 0.1 m up for 0.4 s."""
    times = np.arange(100) / 100.0
    z = np.where(times < 0.6, 0.36 - speed * times, -0.36 + 0.72 * (times - 0.6) / 0.4)
    y = 0.09 + np.where(times < 0.6, 0.0, 0.1 * np.sin(np.pi * (times - 0.6) / 0.4))
    return np.stack([np.zeros(100), y, z], axis=-1)[:, None], times


def test_ground_velocity_of_an_in_place_walk():
    ankle, times = treadmill()
    velocity = np.gradient(ankle, times, axis=0)
    np.testing.assert_allclose(ground_velocity(ankle[..., 1] - 0.09, velocity, 0.8), [0.0, 0.0, 1.2], atol=1e-9)


def test_detect_stance_on_a_treadmill():
    ankle, times = treadmill()
    track = detect_stance(ankle, times, np.array([0.09]), 0.8, loop=True)
    np.testing.assert_allclose(track.velocity, [0.0, 0.0, 1.2], atol=1e-9)
    down = times[track.contact[:, 0]]
    # the floor phase, from the sample after the swing ends (there the central difference still sees it)
    assert down.min() == pytest.approx(0.01) and down.max() == pytest.approx(0.6)
    assert track.at(0.3) == pytest.approx(1.0) and track.at(0.8) == pytest.approx(0.0)
    assert track.at(0.62) == pytest.approx(smoothstep(1.0 - 0.02 / 0.08))  # lifted off after 0.6 s
    # told the clip moves backwards, the floor phase slides at 2.4 m/s > speed_off = 1.6 m/s: never down
    wrong = detect_stance(ankle, times, np.array([0.09]), 0.8, velocity=np.array([0.0, 0.0, -1.2]), loop=True)
    assert not wrong.contact[10:55].any()
    with pytest.raises(ValueError, match=r"\(T, F, 3\)"):
        detect_stance(ankle[:, 0], times, np.array([0.09]), 0.8)


def test_stance_thresholds_scale_with_the_leg():
    ankle, times = treadmill()
    track = detect_stance(ankle * 10.0, times, np.array([0.9]), 8.0, thresholds=Stance(), loop=True)
    np.testing.assert_allclose(track.velocity, [0.0, 0.0, 12.0], atol=1e-8)  # inches or metres: same stance
    np.testing.assert_array_equal(track.contact, detect_stance(ankle, times, np.array([0.09]), 0.8, loop=True).contact)
