"""glTF conversion speed: load the source, write .glb and .gltf, read the .glb back.

Runs on the corpus's largest files of each format (when their loaders are registered)
and on two synthetic scenes (a 100,000-vertex skinned mesh with 64 joints and 4
influences; a 5,000-vertex mesh with 200 morph-target frames).  Best of ``--repeat``
runs, seconds.  Writes benchmarks/results/gltf.json and prints a table.

    python benchmarks/bench_gltf.py [--repeat 3] [--corpus PATH] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

import animkit
from animkit.io.gltf.writer import write_gltf

REPO = Path(__file__).resolve().parent.parent
CORPUS_FILES = [
    "assimp/X/BCN_Epileptic.X",
    "assimp/X/Testwuson.X",
    "assimp/3DS/CameraRollAnimWithChildObject.3ds",
    "assimp/MD2/faerie.md2",
    "assimp/MD2/sydney.md2",
    "assimp/BVH/Boxing_Toes.bvh",
    "assimp/BVH/01_01.bvh",
    "openarena/models/players/major",
    "openarena/models/players/gargoyle",
]


def best(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    """Shortest wall time of ``repeat`` calls and the last result."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return min(times), result


def synthetic_skinned(vertices: int = 100_000, joints: int = 64) -> animkit.Scene:
    """A chain of ``joints`` joints, ``vertices`` vertices with 4 influences, a 2 s clip at 30 keys/s."""
    from animkit import Animation, Channel, Mesh, Node, Sampler, Scene, Skin
    from animkit.scene.transforms import quat_from_axis_angle

    rng = np.random.default_rng(0)
    pos = rng.uniform(-1, 1, (vertices, 3)).astype(np.float32)
    idx = rng.integers(0, vertices, (vertices * 2, 3))
    jt = np.stack([rng.permutation(joints)[:4] for _ in range(64)])[rng.integers(0, 64, vertices)]
    w = rng.uniform(0.1, 1, (vertices, 4))
    nodes = [Node("j0")] + [Node(f"j{k}", k - 1, translation=[0, 0.1, 0]) for k in range(1, joints)]
    nodes.append(Node("mesh", mesh=0, skin=0))
    times = np.arange(61) / 30.0
    samplers = [Sampler(times, quat_from_axis_angle([0, 0, 1], np.sin(times * (k + 1)) * 0.3), "LINEAR")
                for k in range(joints)]
    channels = [Channel(k, k, "rotation") for k in range(joints)]
    mesh = Mesh("big", pos, idx, normals=pos / np.linalg.norm(pos, axis=1, keepdims=True), joints=jt,
                weights=w / w.sum(1, keepdims=True))
    ibm = np.stack([np.eye(4)] * joints)
    return Scene(nodes, [mesh], [Skin(np.arange(joints), ibm)], [Animation("wave", samplers, channels)])


def synthetic_morph(vertices: int = 5_000, frames: int = 200) -> animkit.Scene:
    """``frames`` morph targets of ``vertices`` vertices with a frame-lerp weights clip at 10 frames/s."""
    from animkit import Animation, Channel, Mesh, Node, Sampler, Scene

    rng = np.random.default_rng(1)
    pos = rng.uniform(-1, 1, (vertices, 3)).astype(np.float32)
    targets = rng.normal(0, 0.05, (frames, vertices, 3)).astype(np.float32)
    mesh = Mesh("frames", pos, rng.integers(0, vertices, (vertices, 3)), morph_targets=targets)
    weights = Sampler.one_hot(np.arange(frames) / 10.0, np.arange(frames), frames, "LINEAR")
    anim = Animation("all", [weights], [Channel(0, 0, "weights")])
    return Scene([Node("m", mesh=0)], [mesh], animations=[anim])


def measure(name: str, load: Callable[[], animkit.Scene], origin: Path | None, repeat: int, work: Path) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t_load, scene = best(load, repeat)
        glb, gltf = work / "out.glb", work / "out.gltf"
        t_glb, report = best(lambda: write_gltf(scene, glb, source=origin), repeat)
        t_gltf, _ = best(lambda: write_gltf(scene, gltf, source=origin), repeat)
        t_read, _ = best(lambda: animkit.load(glb), repeat)
    return {
        "name": name,
        "vertices": int(sum(m.num_vertices for m in scene.meshes)),
        "morph_targets": int(sum(m.num_morph_targets for m in scene.meshes)),
        "animations": len(scene.animations),
        "keys": int(sum(a.num_keys for a in scene.animations)),
        "load_s": round(t_load, 4),
        "write_glb_s": round(t_glb, 4),
        "write_gltf_s": round(t_gltf, 4),
        "convert_s": round(t_load + t_glb, 4),
        "read_glb_s": round(t_read, 4),
        "glb_bytes": glb.stat().st_size,
        "lost": len(report.lost),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--corpus", default=os.environ.get("ANIMKIT_CORPUS", str(REPO.parent / "shared" / "corpus")))
    parser.add_argument("--out", default=str(REPO / "benchmarks" / "results" / "gltf.json"))
    args = parser.parse_args()
    corpus = Path(args.corpus)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for rel in CORPUS_FILES:
            path = corpus / rel
            if not path.exists():
                continue
            try:
                rows.append(measure(rel, lambda p=path: animkit.load(p), path, args.repeat, work))
            except (animkit.AnimkitError, OSError) as exc:
                print(f"skip {rel}: {exc}")
        rows.append(measure("synthetic skinned 100k x 64 joints", synthetic_skinned, None, args.repeat, work))
        rows.append(measure("synthetic morph 5k x 200 frames", synthetic_morph, None, args.repeat, work))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"repeat": args.repeat, "results": rows}, indent=2))
    print(f"{'file':44} {'verts':>7} {'keys':>8} {'load s':>8} {'glb s':>8} {'gltf s':>8} {'read s':>8} {'MB':>7}")
    for r in rows:
        print(f"{r['name'][:44]:44} {r['vertices']:7d} {r['keys']:8d} {r['load_s']:8.3f} {r['write_glb_s']:8.3f} "
              f"{r['write_gltf_s']:8.3f} {r['read_glb_s']:8.3f} {r['glb_bytes'] / 1e6:7.2f}")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
