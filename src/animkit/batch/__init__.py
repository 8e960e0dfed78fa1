"""Whole asset libraries at once on Dask: ``animkit batch convert / info / sample / report``.

``discover`` finds the models under a folder (the registry's sniffing, Quake 3 player
folders, pk3 / zip members read in place); ``tasks.run_job`` does one model's work with the
same library functions as the single-file commands; ``engine.run_batch`` plans the run
against the manifest in OUT (``manifest``: resumable, nothing overwritten without force)
and maps the work over a Dask cluster; ``report`` writes the HTML page.  Dask
(``pip install 'animkit[batch]'``) is imported only when a run starts.
"""

from __future__ import annotations

from animkit.batch.discover import Item
from animkit.batch.engine import require_dask, run_batch

__all__ = ["Item", "require_dask", "run_batch"]
