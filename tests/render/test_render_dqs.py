"""Dual-quaternion skinning in the renderer: the vertex shader and the CPU path draw the same picture,
and a 180-degree twist keeps the cylinder's width where linear blend pinches it to a point."""

from __future__ import annotations

import numpy as np
import pytest

from animkit.cli import main
from animkit.scene.model import Animation, Channel, Mesh, Node, Sampler, Scene, Skin
from animkit.scene.transforms import quat_from_axis_angle


def twisted_cylinder_scene(radius: float = 0.3) -> Scene:
    """A cylinder along x (0..2) on two joints with a weight ramp over 0.5..1.5; joint 2 twists 179.8 deg about x."""
    rings, segs = 41, 32
    x = np.linspace(0.0, 2.0, rings)
    a = np.linspace(0.0, 2 * np.pi, segs, endpoint=False)
    pos = np.stack(np.broadcast_arrays(x[:, None], np.cos(a)[None] * radius, np.sin(a)[None] * radius), -1).reshape(-1, 3)
    r, s = np.meshgrid(np.arange(rings - 1), np.arange(segs), indexing="ij")
    i0, i1 = r * segs + s, r * segs + (s + 1) % segs
    idx = np.concatenate([np.stack([i0, i0 + segs, i1], -1), np.stack([i1, i0 + segs, i1 + segs], -1)]).reshape(-1, 3)
    w1 = np.clip(pos[:, 0] - 0.5, 0.0, 1.0)
    normals = np.c_[np.zeros(len(pos)), pos[:, 1:] / radius]
    mesh = Mesh("cylinder", positions=pos, indices=idx, normals=normals, joints=np.tile([0, 1], (len(pos), 1)),
                weights=np.stack([1 - w1, w1], 1))
    ib = np.tile(np.eye(4, dtype=np.float32), (2, 1, 1))
    ib[1, 0, 3] = -1.0
    twist = Sampler([0.0, 1.0], quat_from_axis_angle([1, 0, 0], np.radians([0.0, 179.8])), "LINEAR")
    return Scene(nodes=[Node("root"), Node("twist", 0, translation=[1, 0, 0]), Node("cylinder", mesh=0, skin=0)],
                 meshes=[mesh], skins=[Skin([0, 1], ib)], animations=[Animation("twist", [twist], [Channel(0, 1, "rotation")])])


def column_height(image: np.ndarray, background: np.ndarray, column: int) -> int:
    """Rows of one pixel column that differ from the empty scene (the model's height there)."""
    return int(np.count_nonzero(np.abs(image[:, column].astype(int) - background[:, column]).max(axis=-1) > 30))


def test_dqs_on_gpu_and_cpu_agree_and_keep_the_width(gl: None) -> None:
    from animkit.render.camera import animation_bounds, framed_camera
    from animkit.render.renderer import Renderer

    scene = twisted_cylinder_scene()
    empty = Scene(nodes=scene.nodes[:2])
    bounds = animation_bounds(scene, scene.animations[0])
    cam = framed_camera(*bounds, "front", 4 / 3)
    pictures = {}
    for method in ("lbs", "dqs"):
        for where in ("gpu", "cpu"):
            r = Renderer(scene, (160, 120), skinning=where, method=method, samples=0)
            pictures[method, where] = r.render(r.frame(scene.animations[0], 1.0), cam, bounds=bounds)
            r.release()
    r = Renderer(empty, (160, 120), samples=0)
    floor = r.render(r.frame(None, 0.0), cam, bounds=bounds).astype(int)
    r.release()
    for method in ("lbs", "dqs"):
        diff = np.abs(pictures[method, "gpu"].astype(int) - pictures[method, "cpu"]).max(axis=-1) > 30
        assert diff.mean() < 0.002, method
    middle = 80  # the image centre is the cylinder's middle, where the weights are 0.5 / 0.5
    end = 20
    lbs_mid, dqs_mid = (column_height(pictures[m, "gpu"], floor, middle) for m in ("lbs", "dqs"))
    dqs_end = column_height(pictures["dqs", "gpu"], floor, end)
    assert lbs_mid <= 0.25 * dqs_end  # the candy wrapper
    assert abs(dqs_mid - dqs_end) <= 0.1 * dqs_end  # dual quaternions keep the width


def test_render_cli_skinning_method_dqs(gl: None, tmp_path, capsys) -> None:
    from animkit import save

    pytest.importorskip("pygltflib")
    model = tmp_path / "twist.glb"
    save(twisted_cylinder_scene(), model)
    for method in ("lbs", "dqs"):
        out = tmp_path / f"{method}.png"
        assert main(["render", str(model), "--time", "1", "-o", str(out), "--size", "96x72",
                     "--skinning-method", method]) == 0
        assert out.exists()
    from PIL import Image

    a = np.asarray(Image.open(tmp_path / "lbs.png")).astype(int)
    b = np.asarray(Image.open(tmp_path / "dqs.png")).astype(int)
    assert (np.abs(a - b).max(axis=-1) > 30).mean() > 0.02  # the twist looks different
