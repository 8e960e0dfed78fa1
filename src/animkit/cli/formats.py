"""``animkit formats``: what reads and writes what, and the optional extra each needs."""

from __future__ import annotations

import argparse
from typing import Any

from animkit.cli.common import arguments, command, print_json
from animkit.cli.tables import print_table


@command("formats", "what reads and writes what, and the optional extra each needs")
@arguments(lambda p: p.add_argument("--json", action="store_true", help="one JSON object"))
def cmd_formats(args: argparse.Namespace) -> int:
    from animkit.io.registry import describe_formats

    rows = describe_formats()
    if args.json:
        print_json({"formats": rows, "pictures": PICTURE_OUTPUTS})
        return 0

    def needs(row: dict[str, Any]) -> str:
        parts = [f"{what}: animkit[{n['extra']}]" + ("" if n["installed"] else " (not installed)")
                 for what, n in (("read", row["read_needs"]), ("write", row["write_needs"])) if n]
        return ", ".join(parts) or "-"

    print_table("formats", ["format", "extensions", "reads", "writes", "needs", "load options", "what"], [
        [r["name"], " ".join([*r["extensions"], *(["or a folder"] if r["extensions"] else ["a folder"])] if r["reads_folders"]
                 else r["extensions"]),
         "yes" if r["reads"] else "-", "yes" if r["writes"] else "-", needs(r), ", ".join(r["options"]) or "-",
         r["description"]] for r in rows])
    for p in PICTURE_OUTPUTS:
        print(f"animkit {p['command']} writes {' '.join(p['extensions']) or 'nothing (a window)'}: "
              f"needs animkit[{p['extra']}]")
    return 0


PICTURE_OUTPUTS = [{"command": "render", "extensions": [".png", ".gif", ".mp4"], "extra": "render"},
                   {"command": "view", "extensions": [], "extra": "view"}]
"""Not formats of the registry: pictures, videos and the viewer, and their extras."""
