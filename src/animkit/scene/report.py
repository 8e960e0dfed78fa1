"""What a loader read: ``Scene.source``, a typed record of the file's facts and of what did not come across as is.

Every loader sets ``scene.source`` to a ``SourceReport`` subclass of its own
(``animkit.io.report``): the format's name, the file, typed fields with what the
file held (counts, versions, settings) and ``changes``, one ``Change`` per kind of
thing that was dropped or converted on the way into the Scene, with how many and
why.  ``to_json`` is the ``details`` object of ``animkit info --json``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, ClassVar, Literal

#: what happened to a thing the file held: left out of the Scene, or brought in changed
Action = Literal["dropped", "converted"]


@dataclass(frozen=True)
class Change:
    """A kind of thing the file held that the Scene does not hold as the file said it.

    ``what`` is a stable snake_case key (``influences_dropped``, a template name ...);
    ``count`` how many; ``names`` the things themselves where the loader kept them
    (``missing_joints``); ``reason`` one sentence for the user.
    """

    what: str
    count: int
    action: Action
    reason: str = ""
    names: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """One row of the ``changes`` table: what, count, action, reason (and names when there are any)."""
        out: dict[str, Any] = {"what": self.what, "count": self.count, "action": self.action, "reason": self.reason}
        if self.names:
            out["names"] = list(self.names)
        return out


def row(obj: Any, leave_out: tuple[str, ...] = ()) -> dict[str, Any]:
    """A dataclass as a table row, in field order, less ``leave_out``; optional fields (default None) left out
    while None."""
    return {f.name: getattr(obj, f.name) for f in fields(obj)
            if f.name not in leave_out and not (f.default is None and getattr(obj, f.name) is None)}


@dataclass(kw_only=True)
class SourceReport:
    """The base of every format's report: its format name, the file and the changes.

    Subclasses add typed fields for what the file held and write ``held_json``,
    their part of the ``info --json`` ``details`` object (a section name to a
    ``{what: value}`` dict or a list of rows); ``to_json`` adds ``changes``.
    """

    #: the registry's name of the format (``fbx``, ``3ds`` ...)
    format: ClassVar[str] = ""
    #: the file (or folder) as the loader was given it; "" when read from bytes
    file: str = ""
    changes: list[Change] = field(default_factory=list)

    #: the name of the format's own section in ``held_json`` when it is not the format's name (``motion`` ...)
    section: ClassVar[str] = ""

    def held_fields(self, *tables: str) -> dict[str, Any]:
        """The format's own section: its fields but file, changes and ``tables`` (those a subclass writes as
        sections of their own), in field order; one that defaults to None is left out while None."""
        return row(self, ("file", "changes", *tables))

    def held_json(self) -> dict[str, Any]:
        """The format's own sections: by default one, ``held_fields`` named ``section`` (or after the format)."""
        return {self.section or self.format: self.held_fields()}

    def text_sections(self) -> dict[str, Any]:
        """The sections ``animkit info`` prints as tables (before its ``dropped or converted`` table): ``held_json``
        less what only repeats ``changes`` (a format's counter dict kept for the JSON's old layout)."""
        drop = self.repeats_changes
        return {k: {a: b for a, b in v.items() if a not in drop} if isinstance(v, dict) else v
                for k, v in self.held_json().items() if k not in drop}

    #: sections (or, inside the format's own section, keys) of ``held_json`` that only repeat ``changes``
    repeats_changes: ClassVar[tuple[str, ...]] = ()

    def to_json(self) -> dict[str, Any]:
        """``details`` of ``animkit info --json``: the format's sections, then ``changes`` when there are any."""
        out = self.held_json()
        if self.changes:
            out["changes"] = [c.to_json() for c in self.changes]
        return out

    def change(self, what: str) -> Change | None:
        """The change called ``what``, or None when nothing of that kind was dropped or converted."""
        return next((c for c in self.changes if c.what == what), None)

    def count(self, what: str) -> int:
        """How many of ``what`` were dropped or converted (0 when none)."""
        c = self.change(what)
        return 0 if c is None else c.count
