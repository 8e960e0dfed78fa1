"""Readable output of the ``animkit`` commands: tables (rich), counts and plurals."""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any


def print_table(title: str, headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """A table on stdout: as wide as it needs in a pipe or file, the terminal's width on one
    (headers are words, so they wrap there instead of being cut)."""
    import re

    from rich.console import Console
    from rich.measure import Measurement
    from rich.table import Table
    from rich.text import Text

    cells = [[cell_text(c) for c in r] for r in rows]
    table = Table(title=Text(title), title_justify="left")
    for i, h in enumerate(headers):  # numbers right, words left
        numeric = bool(cells) and all(re.fullmatch(r"-|[-+]?[\d,.]+(e[-+]?\d+)?", r[i]) for r in cells)
        table.add_column(Text(h.replace("_", " ")), justify="right" if numeric else "left")
    for r in cells:
        table.add_row(*map(Text, r))  # Text: a name like 'animkit[gltf]' is not markup
    console = Console()
    if not console.is_terminal:
        wide = Console(width=100_000)
        console = Console(width=Measurement.get(wide, wide.options, table).maximum)
    console.print(table)


def cell_text(value: Any) -> str:
    """Counts with thousands separators, floats to 6 significant digits, the rest as str."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):  # NumPy scalars are registered there too
        return str(value)
    if isinstance(value, numbers.Integral):
        return f"{value:,}"
    x = float(value)  # a numbers.Real (NumPy's included) converts
    return f"{x:,.6g}" if abs(x) >= 1e-4 or x == 0 else f"{x:.3g}"


def plural(count: int, noun: str, nouns: str | None = None) -> str:
    """'1 node', '3 nodes', '1,024 nodes'; ``nouns`` where the plural is not noun + s ('meshes')."""
    return f"{count:,} {noun if count == 1 else nouns or noun + 's'}"
