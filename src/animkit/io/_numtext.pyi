"""Types of the compiled ``animkit.io._numtext`` (src/animkit/io/_numtext.c; read through ``animkit.io.numtext``)."""

def decimals(text: str | bytes, comma: bool, integer: bool, /) -> bytearray | None:
    """The plain decimal numbers of ``text`` as float64 (int64 with ``integer``) bytes, or None."""

def md5_tokens(text: str | bytes, /) -> tuple[bytearray, bytearray, bytearray, bytearray] | None:
    """(kinds, int64 starts, int64 ends, float64 values) of the tokens of an MD5 text, or None."""

def dae_strip(data: bytes, marker: bytes, min_run: int, /) -> tuple[bytes, bytes] | None:
    """A COLLADA document with its long number runs replaced by ``marker`` + their number, and the runs' int64
    (start, end) offsets; or None."""

def dae_numbers(data: bytes, start: int, end: int, integer: bool, /) -> bytearray | None:
    """Exactly ``decimals(data[start:end], False, integer)``, read in place."""

def xml_counts(data: bytes, /) -> tuple[int, int, int, int]:
    """``data.count`` of ``<``, ``</``, ``="`` and ``='``."""

def dae_folded(positions: bytes, tri: bytes, sizes: bytes, points: bytes = ..., /) -> bytearray | None:
    """One flag a polygon: whether its fan folds over itself (``collada.geometry.fix_concave``'s test), or None."""
def md5_mesh(text: str, max_slots_base: int, slots_per_record: int, /) -> tuple[
        str, list[str], bytearray, bytearray, list[tuple[str, bytearray, bytearray, bytearray]]] | None:
    """(commandline, names, int64 parents, float64 joints, [(shader, verts, tris, weights)]) of a whole .md5mesh
    as ``parse.compiled_mesh_file`` reads them, or None (the Python readers read the text)."""
