"""MSZIP decompression of ``tzip`` / ``bzip`` .x bodies.

Layout ([MS-MCI] MSZIP blocks, as Wine's d3dxof reads them): after the 16-byte header a u32 gives the
size of the decompressed file *including* the header; then blocks back to
back, each ``u16 uncompressed size (<= 32768), u16 compressed size C (counting
the 2 signature bytes), b"CK", C - 2 bytes of raw deflate``.  Blocks share the
deflate history: each block is inflated with the previous 32 KiB of output as
the preset dictionary (zlib ``wbits=-15``, ``zdict``), as assimp does.

Every size is checked before use: a block that claims more bytes than the file
holds, lacks its ``CK`` signature, inflates to a size other than the one it
declares, or a body that grows past the size the header gives, is a
FormatError with the block's byte offset.

Memory: the header's size is checked against a cap before anything is
allocated -- by default ``inflation_cap(file size)``, the smaller of
``MAX_RATIO`` (64) times the file size and ``MAX_INFLATED`` (512 MiB); the
format itself allows 4 GiB, so a small file could otherwise make the reader
hold gigabytes.  A larger cap is the caller's choice (``max_inflated``, the
``.x`` loader's ``max_inflated_bytes`` option).  The blocks are inflated
straight into one buffer of the declared size (no list of pieces joined at
the end), so the peak is that buffer plus one block.
"""

from __future__ import annotations

import struct
import zlib

from animkit.errors import FormatError, SourcePath

BLOCK_MAX = 32768
WINDOW = 32768
MAX_RATIO = 64
"""Default cap on the decompressed size, as a multiple of the compressed file's size."""
MAX_INFLATED = 512 << 20
"""Default cap on the decompressed size in bytes, whatever the file's size."""


def inflation_cap(file_size: int) -> int:
    """The default largest decompressed size (header included) accepted for a file of ``file_size`` bytes."""
    return min(MAX_RATIO * file_size, MAX_INFLATED)


def _block(data: bytes, p: int, history: memoryview, path: SourcePath) -> tuple[bytes, int]:
    """Inflate the block at ``p``; returns its bytes and the offset of the next block."""
    if p + 6 > len(data):
        raise FormatError("the file ends inside an MSZIP block header", path, offset=p)
    raw_size, comp_size = struct.unpack_from("<HH", data, p)
    if data[p + 4:p + 6] != b"CK":
        raise FormatError("an MSZIP block lacks its 'CK' signature", path, offset=p + 4)
    if raw_size > BLOCK_MAX or comp_size < 2:
        raise FormatError(f"an MSZIP block declares {raw_size} bytes from {comp_size - 2} compressed bytes", path, offset=p)
    end = p + 4 + comp_size
    if end > len(data):
        raise FormatError(f"an MSZIP block of {comp_size} bytes runs past the end of the file ({len(data)} bytes)",
                          path, offset=p)
    inflater = zlib.decompressobj(-15, zdict=history) if len(history) else zlib.decompressobj(-15)
    try:
        out = inflater.decompress(memoryview(data)[p + 6:end], raw_size + 1)
    except zlib.error as exc:
        raise FormatError(f"an MSZIP block does not inflate ({exc})", path, offset=p + 6) from None
    if len(out) != raw_size or not inflater.eof:
        raise FormatError(f"an MSZIP block inflates to {len(out)}{'+' if not inflater.eof else ''} bytes, "
                          f"not the {raw_size} it declares", path, offset=p)
    return out, end


def decompress(data: bytes, path: SourcePath = None, max_inflated: int | None = None) -> bytearray:
    """The body (bytes after the 16-byte header) of a ``tzip`` / ``bzip`` file, in one buffer.

    ``max_inflated``: the largest decompressed size (header included) accepted,
    in bytes; None for ``inflation_cap(len(data))``.  A header declaring more
    is a FormatError before anything is allocated.
    """
    if len(data) < 20:
        raise FormatError("a compressed .x file needs a 4-byte size after its header", path, offset=16)
    (total,) = struct.unpack_from("<I", data, 16)
    if total < 16:
        raise FormatError(f"the decompressed size {total} is smaller than the header", path, offset=16)
    cap = inflation_cap(len(data)) if max_inflated is None else max_inflated
    if total > cap:
        why = "the max_inflated_bytes option" if max_inflated is not None else \
            f"{MAX_RATIO}x the file size or {MAX_INFLATED >> 20} MiB, the smaller; the max_inflated_bytes option raises it"
        raise FormatError(f"the header declares {total} decompressed bytes, more than the {cap} allowed ({why})",
                          path, offset=16)
    body_size = total - 16
    body = bytearray(body_size)
    done = 0
    p = 20
    with memoryview(body) as view:
        while p < len(data):
            block, p = _block(data, p, view[max(0, done - WINDOW):done], path)
            if done + len(block) > body_size:
                raise FormatError(f"the MSZIP blocks inflate to more than the {body_size} bytes the header gives",
                                  path, offset=16)
            view[done:done + len(block)] = block
            done += len(block)
    if done != body_size:
        raise FormatError(f"the MSZIP blocks hold {done} of the {body_size} bytes the header gives (truncated?)",
                          path, offset=len(data))
    return body


def compress(body: bytes, shared_history: bool = True, level: int = 9) -> bytes:
    """MSZIP blocks (with the u32 size) for ``body``: for writing test fixtures.

    ``shared_history`` uses the previous 32 KiB as the preset dictionary (MS-MCI
    style); False makes every block independent (readable by Wine too).
    """
    out = [struct.pack("<I", len(body) + 16)]
    history = b""
    for start in range(0, len(body), BLOCK_MAX):
        chunk = body[start:start + BLOCK_MAX]
        if shared_history and history:
            comp = zlib.compressobj(level, zlib.DEFLATED, -15, zdict=history)
        else:
            comp = zlib.compressobj(level, zlib.DEFLATED, -15)
        deflated = comp.compress(chunk) + comp.flush(zlib.Z_FINISH)
        out.append(struct.pack("<HH", len(chunk), len(deflated) + 2) + b"CK" + deflated)
        history = (history + chunk)[-WINDOW:]
    return b"".join(out)
