"""Small COLLADA documents written in code for the reader's tests (tests/test_collada*.py).

Each function returns an XML fragment; ``document(...)`` wraps the libraries.  Numbers are
written with ``repr`` so the reader sees exactly the float64 the test computes with.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def nums(values: Sequence[float] | np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in np.asarray(values, np.float64).reshape(-1))


def source(sid: str, values: Sequence[float] | np.ndarray, params: Sequence[str] = ("X", "Y", "Z"),
           kind: str = "float") -> str:
    """A <source> with a float_array (or Name_array when kind == 'name') read through an accessor."""
    stride = 16 if params == ("TRANSFORM",) else len(params)
    ptype = "float4x4" if params == ("TRANSFORM",) else "name" if kind == "name" else "float"
    if kind == "name":
        words = list(values)
        array = f'<Name_array id="{sid}-a" count="{len(words)}">{" ".join(words)}</Name_array>'
        count = len(words)
    else:
        flat = np.asarray(values, np.float64).reshape(-1)
        array = f'<float_array id="{sid}-a" count="{flat.size}">{nums(flat)}</float_array>'
        count = flat.size // stride
    ps = "".join(f'<param name="{p}" type="{ptype}"/>' for p in params)
    return (f'<source id="{sid}">{array}<technique_common><accessor source="#{sid}-a" count="{count}" '
            f'stride="{stride}">{ps}</accessor></technique_common></source>')


def geometry(gid: str, positions: np.ndarray, primitives: str, extra_sources: str = "") -> str:
    return (f'<geometry id="{gid}" name="{gid}"><mesh>{source(gid + "-pos", positions)}{extra_sources}'
            f'<vertices id="{gid}-v"><input semantic="POSITION" source="#{gid}-pos"/></vertices>'
            f"{primitives}</mesh></geometry>")


def vertex_input(gid: str, offset: int = 0) -> str:
    return f'<input semantic="VERTEX" source="#{gid}-v" offset="{offset}"/>'


def skin(cid: str, geometry_id: str, joints: Sequence[str], inverse_binds: np.ndarray, vcount: Sequence[int],
         pairs: Sequence[int], weights: Sequence[float], bind_shape: np.ndarray | None = None) -> str:
    bsm = np.eye(4) if bind_shape is None else bind_shape
    return (f'<controller id="{cid}"><skin source="#{geometry_id}"><bind_shape_matrix>{nums(bsm)}</bind_shape_matrix>'
            f'{source(cid + "-j", joints, ("JOINT",), "name")}{source(cid + "-ibm", inverse_binds, ("TRANSFORM",))}'
            f'{source(cid + "-w", weights, ("WEIGHT",))}'
            f'<joints><input semantic="JOINT" source="#{cid}-j"/><input semantic="INV_BIND_MATRIX" source="#{cid}-ibm"/>'
            f'</joints><vertex_weights count="{len(vcount)}"><input semantic="JOINT" source="#{cid}-j" offset="0"/>'
            f'<input semantic="WEIGHT" source="#{cid}-w" offset="1"/><vcount>{" ".join(map(str, vcount))}</vcount>'
            f'<v>{" ".join(map(str, pairs))}</v></vertex_weights></skin></controller>')


def morph(cid: str, base: str, targets: Sequence[str], weights: Sequence[float], method: str = "NORMALIZED") -> str:
    return (f'<controller id="{cid}"><morph source="#{base}" method="{method}">'
            f'{source(cid + "-targets", targets, ("IDREF",), "name").replace("Name_array", "IDREF_array")}'
            f'{source(cid + "-weights", weights, ("MORPH_WEIGHT",))}'
            f'<targets><input semantic="MORPH_TARGET" source="#{cid}-targets"/>'
            f'<input semantic="MORPH_WEIGHT" source="#{cid}-weights"/></targets></morph></controller>')


def animation(aid: str, target: str, times: Sequence[float], values: np.ndarray, interpolation: str | Sequence[str],
              in_tangents: np.ndarray | None = None, out_tangents: np.ndarray | None = None,
              children: str = "") -> str:
    """An <animation> with one sampler and channel; ``values`` (K,) or (K, n); tangents (K, m)."""
    values = np.asarray(values, np.float64).reshape(len(times), -1)
    n = values.shape[1]
    names = [interpolation] * len(times) if isinstance(interpolation, str) else list(interpolation)
    params = ("TRANSFORM",) if n == 16 else tuple("XYZW"[:n]) if n > 1 else ("ANGLE",)
    parts = [source(aid + "-in", times, ("TIME",)), source(aid + "-out", values, params),
             source(aid + "-interp", names, ("INTERPOLATION",), "name")]
    inputs = ['<input semantic="INPUT" source="#{0}-in"/>', '<input semantic="OUTPUT" source="#{0}-out"/>',
              '<input semantic="INTERPOLATION" source="#{0}-interp"/>']
    for semantic, tangents in (("IN_TANGENT", in_tangents), ("OUT_TANGENT", out_tangents)):
        if tangents is not None:
            tangents = np.asarray(tangents, np.float64).reshape(len(times), -1)
            tparams = tuple(f"P{k}" for k in range(tangents.shape[1]))
            parts.append(source(f"{aid}-{semantic.lower()}", tangents, tparams))
            inputs.append(f'<input semantic="{semantic}" source="#{{0}}-{semantic.lower()}"/>')
    sampler = f'<sampler id="{aid}-s">{"".join(i.format(aid) for i in inputs)}</sampler>'
    return (f'<animation id="{aid}" name="{aid}">{"".join(parts)}{sampler}'
            f'<channel source="#{aid}-s" target="{target}"/>{children}</animation>')


def document(geometries: str = "", controllers: str = "", animations: str = "", nodes: str = "", clips: str = "",
             materials: str = "", up_axis: str = "Y_UP", meter: float = 1.0, scene_id: str = "vs") -> str:
    libs = [f"<library_geometries>{geometries}</library_geometries>" if geometries else "",
            f"<library_controllers>{controllers}</library_controllers>" if controllers else "",
            f"<library_animations>{animations}</library_animations>" if animations else "",
            f"<library_animation_clips>{clips}</library_animation_clips>" if clips else "",
            materials]
    return ('<?xml version="1.0" encoding="utf-8"?>\n'
            '<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">'
            f'<asset><unit meter="{meter!r}" name="u"/><up_axis>{up_axis}</up_axis></asset>{"".join(libs)}'
            f'<library_visual_scenes><visual_scene id="{scene_id}" name="fixture">{nodes}</visual_scene>'
            f'</library_visual_scenes><scene><instance_visual_scene url="#{scene_id}"/></scene></COLLADA>')
