"""Quake 2 and Quake 3: ``.md2`` and ``.md3`` readers and writers, Quake 3 players (a folder of
lower / upper / head ``.md3`` with ``animation.cfg``), and the pieces they share.

* ``formats``: the registry's three formats (md2, md3, q3player), whose readers and writers are
  imported on first use;
* ``md2``, ``md3``, ``player``: the readers; ``md2_write``, ``md3_write`` and ``bake`` the writers;
* ``normals`` (the normal tables), ``tags``, ``skins`` (skins, shaders, textures), ``common``.

Nothing is imported here, so loading one format costs only its own modules.
"""
