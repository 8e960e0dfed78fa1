"""Least-squares fitted keys (ops.fit) and clips resampled before compression (compress_clip(fps=...)).

The references are independent: NumPy's dense solver for the tridiagonal system and for the
least-squares problem, and hand-built tracks whose fitted answer is known (a zig-zag about a line:
its best line is the line, its best subset of samples is every sample).
"""

from __future__ import annotations

import numpy as np
import pytest

from animkit.anim.sampling import sample, slerp
from animkit.ops.compress import FIT_START, compress_clip, raw_bytes, resampled
from animkit.ops.fit import Fitter, fit_keys, fit_values, tridiagonal_solve
from animkit.ops.pose_error import ErrorMeter
from animkit.ops.reduce import keep_mask, optimal_keep, quat_angle_deg
from animkit.scene.model import Animation, Channel, Sampler, Scene
from animkit.scene.transforms import quat_from_axis_angle
from test_compress import chain


@pytest.mark.parametrize("m", [1, 2, 3, 7, 64, 1000])
def test_cyclic_reduction_solves_the_tridiagonal_system(m: int):
    rng = np.random.default_rng(m)
    off = rng.random(m)
    diag = 2.5 + rng.random(m)
    rhs = rng.normal(size=(m, 3))
    dense = np.diag(diag) + np.diag(off[:-1], 1) + np.diag(off[:-1], -1)
    got = tridiagonal_solve(np.concatenate([[0.0], off[:-1]]), diag, off, rhs)
    np.testing.assert_allclose(got, np.linalg.solve(dense, rhs), rtol=1e-10, atol=1e-12)


def test_fitted_values_are_the_least_squares_solution():
    rng = np.random.default_rng(3)
    times = np.sort(rng.random(40)) * 2.0
    values = rng.normal(size=(40, 2))
    knots = np.array([0, 5, 11, 12, 30, 39])
    weights = rng.random(40) + 0.1
    basis = np.zeros((40, knots.size))  # hat functions at the knot times, built by hand
    for j, k in enumerate(knots):
        t = times[k]
        if j > 0:
            lo = times[knots[j - 1]]
            inside = (times >= lo) & (times <= t)
            basis[inside, j] = (times[inside] - lo) / (t - lo)
        if j < knots.size - 1:
            hi = times[knots[j + 1]]
            inside = (times >= t) & (times <= hi)
            basis[inside, j] = (hi - times[inside]) / (hi - t)
    sw = np.sqrt(weights)[:, None]
    want = np.linalg.lstsq(basis * sw, values * sw, rcond=None)[0]
    np.testing.assert_allclose(fit_values(times, values, knots, weights), want, rtol=1e-8, atol=1e-10)


def test_a_zigzag_about_a_line_needs_two_fitted_keys_and_every_sample_as_a_subset():
    times = np.linspace(0.0, 1.0, 41)
    jitter = 0.01 * np.where(np.arange(41) % 2 == 0, 1.0, -1.0)
    values = np.stack([3.0 * times + jitter, -times], axis=1)
    tol = 0.012  # above the jitter, below twice it
    subset = optimal_keep(times, values, tol)
    assert subset.sum() == 41  # any line between two samples misses a neighbour by 2 x 0.01
    mask, keys = fit_keys(times, values, tol)
    assert mask.sum() == 2 and mask[0] and mask[-1]
    np.testing.assert_allclose(keys, [[0.0, 0.0], [3.0, -1.0]], atol=1e-3)  # the line itself
    err = Fitter(times, values).errors(np.flatnonzero(mask), keys)
    assert err.max() <= tol


def test_fitted_rotations_are_checked_as_slerped_16_bit_keys():
    times = np.linspace(0.0, 2.0, 241)
    zigzag = np.radians(0.15) * np.where(np.arange(241) % 2 == 0, 1.0, -1.0)  # frame to frame, as mocap jitters
    angle = 0.8 * np.sin(1.7 * times) + zigzag
    q = quat_from_axis_angle([0.0, 0.6, 0.8], angle)
    q[::3] *= -1.0  # either sign of a quaternion is the same rotation
    tol = 0.2
    start = keep_mask(times, q, FIT_START * tol, rotation=True)  # as compress.fitted_track starts
    mask, keys = fit_keys(times, q, tol, rotation=True, quantize=True, start=start)
    assert np.all(np.abs(keys * 32767 - np.rint(keys * 32767)) < 1e-3)  # 16-bit codes
    knots = np.flatnonzero(mask)
    seg = np.clip(np.searchsorted(knots, np.arange(241), side="right") - 1, 0, knots.size - 2)
    alpha = (times - times[knots[seg]]) / (times[knots[seg + 1]] - times[knots[seg]])
    played = slerp(keys[seg], keys[seg + 1], alpha)  # what a glTF player shows
    assert quat_angle_deg(played, q).max() <= tol
    best_subset = optimal_keep(times, q, tol, rotation=True).sum()
    assert mask.sum() < 0.5 * best_subset, (mask.sum(), best_subset)  # off the samples: fewer than any subset


def test_resampling_keeps_the_curve_and_states_the_error_against_the_source():
    times = np.linspace(0.0, 1.0, 121)
    nodes = chain(2).nodes
    anim = Animation("move", [Sampler(times, np.stack([times, 2 * times, 0 * times], 1))],
                     [Channel(0, 0, "translation")])
    low = resampled(anim, 24)
    np.testing.assert_allclose(low.samplers[0].times, np.arange(25) / 24)
    np.testing.assert_allclose(low.samplers[0].values[:, 1], 2 * np.arange(25) / 24, rtol=1e-6)
    scene = Scene(nodes, animations=[anim])
    _, report = compress_clip(scene, anim, 1e-4, fps=24, optimal=False)
    assert report.fps == 24 and report.raw_bytes_source == raw_bytes(anim) == 121 * 12
    assert report.raw_bytes == 25 * 12 and report.source_error is not None
    assert report.source_error[0] < 1e-6  # a straight line loses nothing at 24 fps (measured 6e-8)
    assert report.keys_after == 2  # and is written as its two ends


def test_fit_writes_fewer_bytes_on_a_jittered_chain_within_the_bound():
    scene = chain(4, keys=241, noise=0.002)
    anim = scene.animations[0]
    bound = 0.01
    plain, r0 = compress_clip(scene, anim, bound, optimal=False, share=False)
    fitted, r1 = compress_clip(scene, anim, bound, optimal=False, share=False, fit=True)
    assert r1.tracks_fitted == 3 and r1.bytes_after <= 0.96 * r0.bytes_after  # measured 7,208 B against 7,608 B
    assert ErrorMeter(scene, anim).measure(fitted).max <= bound  # measured afresh
    # the fitted tracks' keys are off the samples (more than the 16-bit rounding, 1.5e-5, every track has)
    off = [float(np.abs(sample(a, b.times) - b.values).max()) for a, b in zip(anim.samplers, fitted.samplers, strict=True)]
    assert sum(d > 1e-4 for d in off) == r1.tracks_fitted, off


@pytest.mark.extra("gltf")
def test_reduce_command_fits_and_resamples(tmp_path, capsys: pytest.CaptureFixture):
    import json

    import animkit
    from animkit.cli import main
    from animkit.cli.reduce import print_summary
    from helpers import corpus_dir

    src = corpus_dir() / "assimp" / "BVH" / "01_01.bvh"
    out = tmp_path / "walk24.glb"
    assert main(["reduce", str(src), str(out), "--fit", "--fps", "24", "--no-optimal", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    clip = report["clips"][0]
    frames = int(np.floor(22.9249083 * 24 + 1e-9)) + 1 + 1  # k / 24 up to the end, and the end itself
    assert clip["fps"] == 24 and clip["raw_bytes_source"] == 1398016 and clip["raw_bytes"] == frames * 127 * 4
    assert clip["ratio_source"] == pytest.approx(clip["ratio"] * 1398016 / clip["raw_bytes"])
    assert clip["max_error"] <= report["max_error"] and clip["tracks_fitted"] > 0
    assert clip["source_error"][1] > clip["max_error"]  # 24 fps loses what moved between the samples
    scene = animkit.load(src)
    back = animkit.load(out)  # the file against the 24 fps clip, measured afresh
    assert ErrorMeter(back, resampled(scene.animations[0], 24)).measure(back.animations[0]).max <= report["max_error"]
    print_summary(report)
    text = capsys.readouterr().out
    assert "resampled to 24 fps first" in text and "least-squares fitted keys" in text
    assert main(["reduce", str(src), str(tmp_path / "x.glb"), "--fps", "0"]) == 2
    assert "--fps 0 must be a positive rate" in capsys.readouterr().err
