"""``animkit batch report OUT``: one HTML page over a batch run's manifest.

``OUT/animkit-batch.html`` holds the summary (models done, failed by reason, unfinished),
the failures with their messages, and a card per model with a thumbnail rendered by animkit
offscreen (``animkit.render.video.render_to_file``: the model's first clip, half-way through)
kept in ``OUT/animkit-batch-thumbs/`` and reused by the next report.  Where no OpenGL context
can be made (or the render extra is missing), the page is written without thumbnails and
says why.  The page is static (no script), its text escaped, its images relative.
"""

from __future__ import annotations

import hashlib
import html
import os
import time
from collections import Counter
from pathlib import Path
from typing import Any

from animkit.batch.discover import Item
from animkit.batch.manifest import Manifest

PAGE = "animkit-batch.html"
STYLE = ("<style>body{font-family:sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse;margin:.5em 0 1.5em}"
         "td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}td.n{text-align:right}"
         ".grid{display:flex;flex-wrap:wrap;gap:.8em}.model{margin:0;width:SIZEpx;font-size:.8em;word-break:break-all}"
         ".model img,.model .none{width:SIZEpx;height:SIZEpx;background:#eee;display:block}.failed{color:#a00}</style>")
THUMBS = "animkit-batch-thumbs"


def write_report(out: str | os.PathLike[str], *, thumbnails: bool = True, size: int = 160, force: bool = False,
                 progress: bool = False) -> dict[str, Any]:
    """Write the page; returns {page, models, done, failed, unfinished, thumbnails, thumbnail_note}."""
    from animkit.io.atomic import atomic_bytes, check_target

    out = Path(out)
    manifest = Manifest(out)
    if not manifest.path.exists():
        raise FileNotFoundError(f"{manifest.path}: no batch manifest here (run animkit batch convert / info / sample first)")
    if not 16 <= size <= 1024:
        raise ValueError(f"--size must be 16..1024 pixels, got {size}")
    page = out / PAGE
    check_target(page, force)
    rows = sorted(manifest.latest().values(), key=lambda r: r["source"])
    note = None
    thumbs: dict[str, str] = {}
    if thumbnails:
        thumbs, note = _thumbnails(out, [r for r in rows if r["status"] == "done"], size, progress)
    else:
        note = "thumbnails left out (--no-thumbnails)"
    atomic_bytes(page, _page(out, rows, thumbs, note, size).encode("utf-8"), force=force)
    counts = Counter(r["status"] for r in rows)
    return {"page": str(page), "models": len(rows), "done": counts["done"], "failed": counts["failed"],
            "unfinished": counts["started"], "thumbnails": len(thumbs), "thumbnail_note": note}


def _thumbnails(out: Path, rows: list[dict[str, Any]], size: int, progress: bool) -> tuple[dict[str, str], str | None]:
    """source -> thumbnail path relative to OUT, for every model that rendered; and a note when some or all could not."""
    from animkit.errors import MissingDependencyError

    try:
        from animkit.render.context import unavailable_reason

        reason = unavailable_reason()
    except (ImportError, MissingDependencyError) as exc:
        reason = str(exc)
    if reason:
        return {}, f"thumbnails left out: rendering is not available here ({reason})"
    from animkit.cli.progress import frames

    made: dict[str, str] = {}
    failed = 0
    with frames("batch report: thumbnails", len(rows), enabled=progress) as advance:
        for row in rows:
            name = f"{THUMBS}/{hashlib.sha256(row['source'].encode()).hexdigest()[:16]}-{size}.png"
            target = out / name
            if target.exists() or _render(row, target, size):
                made[row["source"]] = name
            else:
                failed += 1
            advance()
    return made, (f"{failed} model(s) could not be rendered; their cards have no picture" if failed else None)


def _render(row: dict[str, Any], target: Path, size: int) -> bool:
    """Render the model of ``row`` (its source, an archive member extracted again) to ``target``; False on any failure."""
    import animkit
    from animkit.batch.tasks import materialise
    from animkit.render.video import Panel, render_to_file

    item = Item(row["source"], row.get("kind", "file"), row.get("path", ""), row.get("format", ""), row.get("size", 0),
                row.get("mtime_ns", 0), row.get("member", ""), tuple(row.get("files", ())))
    if not item.path or not Path(item.path).exists():
        return False
    try:
        with materialise(item) as path:
            scene = animkit.load(path)
            clip = scene.animation()
            t = 0.0 if clip is None else 0.5 * (clip.start + clip.duration)
            render_to_file([Panel(scene, clip, "", str(path))], target, [t], size=(size, size), force=False)
    except Exception:
        return False
    return True


def _page(out: Path, rows: list[dict[str, Any]], thumbs: dict[str, str], note: str | None, size: int) -> str:
    e = html.escape
    counts = Counter(r["status"] for r in rows)
    failed = [r for r in rows if r["status"] == "failed"]
    reasons = Counter(r.get("reason", "?") for r in failed)
    ops = sorted({r.get("op", "?") for r in rows})
    summary = [("models", len(rows)), ("done", counts["done"]), ("failed", counts["failed"]),
               ("unfinished (in flight when a run stopped)", counts["started"])]
    summary += [(f"failed: {reason}", n) for reason, n in reasons.most_common()]
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>animkit batch report: {e(out.name)}</title>",
        STYLE.replace("SIZE", str(size)),
        "</head><body>",
        f"<h1>animkit batch: {e(', '.join(ops))} in {e(str(out))}</h1>",
        f"<p>Written {e(time.strftime('%Y-%m-%d %H:%M:%S'))} from {e(Manifest(out).path.name)}.</p>",
        '<h2>Summary</h2><table id="summary"><tbody>',
        *(f'<tr><th>{e(k)}</th><td class="n" data-key="{e(k)}">{v:,}</td></tr>' for k, v in summary),
        "</tbody></table>",
        f'<h2>Failures ({len(failed)})</h2>',
    ]
    if failed:
        parts += ['<table id="failures"><thead><tr><th>model</th><th>reason</th><th>error</th></tr></thead><tbody>',
                  *(f"<tr><td>{e(r['source'])}</td><td>{e(str(r.get('reason')))}</td><td>{e(str(r.get('error')))}</td></tr>"
                    for r in failed),
                  "</tbody></table>"]
    else:
        parts.append('<p id="failures">None.</p>')
    parts.append(f"<h2>Models ({len(rows)})</h2>")
    if note:
        parts.append(f'<p id="thumbnail-note">{e(note)}</p>')
    parts.append('<div class="grid" id="models">')
    for r in rows:
        picture = (f'<img src="{e(thumbs[r["source"]])}" alt="{e(r["source"])}" width="{size}" height="{size}">'
                   if r["source"] in thumbs else '<div class="none"></div>')
        status = r["status"] if r["status"] != "started" else "unfinished"
        detail = f"{r.get('format', '?')}, {status}"
        if "seconds" in r:
            detail += f", {r['seconds']:.2f} s"
        cls = "model failed" if r["status"] == "failed" else "model"
        parts.append(f'<figure class="{cls}" data-source="{e(r["source"])}" data-status="{e(status)}">{picture}'
                     f"<figcaption>{e(r['source'])}<br>{e(detail)}</figcaption></figure>")
    parts += ["</div>", "</body></html>", ""]
    return "\n".join(parts)
