"""Types of the compiled ``animkit.io._numtext`` (src/animkit/io/_numtext.c; read through ``animkit.io.numtext``)."""

def decimals(text: str | bytes, comma: bool, integer: bool, /) -> bytearray | None:
    """The plain decimal numbers of ``text`` as float64 (int64 with ``integer``) bytes, or None."""

def md5_tokens(text: str | bytes, /) -> tuple[bytes, bytes, bytes, bytearray] | None:
    """(kinds, int64 starts, int64 ends, float64 values) of the tokens of an MD5 text, or None."""
