"""Types of the compiled ``animkit.io._numtext`` (src/animkit/io/_numtext.c; read through ``animkit.io.numtext``)."""

def decimals(text: str | bytes, comma: bool, integer: bool, /) -> bytearray | None:
    """The plain decimal numbers of ``text`` as float64 (int64 with ``integer``) bytes, or None."""

def md5_tokens(text: str | bytes, /) -> tuple[bytearray, bytearray, bytearray, bytearray] | None:
    """(kinds, int64 starts, int64 ends, float64 values) of the tokens of an MD5 text, or None."""

def dae_strip(data: bytes, marker: bytes, min_run: int, /) -> tuple[bytes, bytes, bytes] | None:
    """A COLLADA document with its long number runs replaced by ``marker`` + their number, the runs' int64
    (start, end) offsets and the int64 (offset in the result, line ends) of each cut-out piece with line ends; or
    None."""

def dae_numbers(data: bytes, start: int, end: int, integer: bool, hint: int = -1, /) -> bytearray | None:
    """Exactly ``decimals(data[start:end], False, integer)``, read in place; ``hint`` (the file's count, not trusted)
    sizes the result where plausible."""

def xml_counts(data: bytes, /) -> tuple[int, int, int, int]:
    """``data.count`` of ``<``, ``</``, ``="`` and ``='``."""

def dae_folded(positions: bytes, tri: bytes, sizes: bytes, points: bytes = ..., /) -> bytearray | None:
    """One flag a polygon: whether its fan folds over itself (``collada.geometry.fix_concave``'s test), or None."""

def dae_fan(sizes: bytes, total: int, /) -> bytearray | None:
    """``collada.geometry._fan(sizes)[0]``'s int64 (T, 3) triangles, or None (a negative size, or not ``total``)."""
def md5_mesh(text: str | bytes, max_slots_base: int, slots_per_record: int, /) -> tuple[
        str, list[str], bytearray, bytearray, list[tuple[str, bytearray, bytearray, bytearray]]] | None:
    """(commandline, names, int64 parents, float64 joints, [(shader, verts, tris, weights)]) of a whole .md5mesh
    as ``parse.compiled_mesh_file`` reads them, or None (the Python readers read the text)."""

def md5_anim(text: str | bytes, /) -> tuple[str, int, int, list[str], bytearray, bytearray | None, bytearray,
                                            bytearray] | None:
    """(commandline, frame rate, frames, names, int64 hierarchy, float64 bounds or None, base frame, frames) of a
    whole .md5anim as ``parse.compiled_anim`` reads them, or None (the Python readers read the text)."""

def md5_tracks(flags: object, starts: object, base: object, frames: object, num_frames: int, moving_t: object,
               moving_r: object, still_r: object, /) -> bool | None:
    """The key blocks of ``convert.key_blocks`` written into moving_t, moving_r, still_r: True, or None."""

def md5_skin(meshes: list[tuple[object, object, object, object, object, object]], joint_pos: object,
             joint_quat: object, positions: object, normals: object, joints: object, weights: object, indices: object,
             /) -> bool | None:
    """``convert.skin_group``'s arrays written into positions, normals, joints, weights, indices: True, or None."""

def md5_joints(position: object, orientation: object, parents: object, quat: object, rel_t: object, rel_q: object,
               bind: object, /) -> bool | None:
    """``convert.mesh_joints``' arrays written into quat, rel_t, rel_q, bind: True, or None."""
def base64(text: str | bytes | bytearray | memoryview, /) -> bytes | None:
    """Standard base64 text in its strict form decoded, or None for anything else."""
