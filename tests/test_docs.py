"""The documentation in the repository: links that resolve, a page per registered format, no pointers outside.

Links are Markdown inline links and images (``[text](target)``, ``![alt](target)``) and reference
definitions (``[key]: target``) outside code; a relative target must name a file inside the
repository, and a ``#fragment`` must name a heading of the page it points to (GitHub's anchors).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from animkit.io.registry import formats
from helpers import REPO

DOCS = REPO / "docs"
PAGES = [REPO / "README.md", *sorted(DOCS.rglob("*.md"))]
#: registry name -> its page under docs/formats/ when that is not <name>.md (one page covers both)
PAGE_OF = {"q3player": "md3"}

FENCE = re.compile(r"^(```|~~~).*?^\1[ \t]*$", re.S | re.M)
INLINE_CODE = re.compile(r"`+[^`\n]*`+")
INLINE_LINK = re.compile(r"!?\[[^\]\n]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REFERENCE = re.compile(r"^[ ]{0,3}\[[^\]\n]+\]:\s*<?(\S+?)>?(?:\s+.*)?$", re.M)
HEADING = re.compile(r"^#{1,6}[ \t]+(.+?)[ \t#]*$", re.M)
EXTERNAL = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")  # http:, https:, mailto: ...


def prose(text: str) -> str:
    """The page without fenced code blocks and inline code (links there are code, not links)."""
    return INLINE_CODE.sub("", FENCE.sub("", text))


def links(page: Path) -> list[str]:
    text = prose(page.read_text(encoding="utf-8"))
    return INLINE_LINK.findall(text) + REFERENCE.findall(text)


def anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = INLINE_CODE.sub(lambda m: m.group(0).strip("`"), heading).lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(page: Path) -> set[str]:
    return {anchor(h) for h in HEADING.findall(FENCE.sub("", page.read_text(encoding="utf-8")))}


def test_the_docs_folder_has_its_pages():
    assert (DOCS / "architecture.md").is_file()
    assert len(PAGES) >= 2 + len(set(formats()) - set(PAGE_OF))


def test_the_link_reader_finds_links_and_skips_code():
    text = 'See [a](docs/a.md#x), ![i](img.png "title") and `[no](code.md)`.\n\n```\n[no](fenced.md)\n```\n'
    assert INLINE_LINK.findall(prose(text)) == ["docs/a.md#x", "img.png"]
    assert REFERENCE.findall("[spec]: https://example.org/spec\n") == ["https://example.org/spec"]
    assert anchor("glTF 2.0: converting for `modern` engines") == "gltf-20-converting-for-modern-engines"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_resolves_to_a_file_in_the_repository(page: Path):
    bad = []
    for target in links(page):
        if EXTERNAL.match(target):
            continue
        path_part, _, fragment = target.partition("#")
        resolved = (page.parent / path_part).resolve() if path_part else page.resolve()
        if not resolved.is_relative_to(REPO.resolve()):
            bad.append(f"{target}: outside the repository")
        elif not resolved.is_file():
            bad.append(f"{target}: no such file")
        elif fragment and resolved.suffix == ".md" and fragment not in anchors(resolved):
            bad.append(f"{target}: no heading #{fragment} in {resolved.name}")
    assert not bad, f"{page.relative_to(REPO)}: {bad}"


def test_every_registered_format_has_a_page():
    registered = formats()
    missing = []
    for name in registered:
        page = DOCS / "formats" / f"{PAGE_OF.get(name, name)}.md"
        if not page.is_file():
            missing.append(f"{name}: {page.relative_to(REPO)}")
        elif f"`{name}`" not in page.read_text(encoding="utf-8"):
            missing.append(f"{name}: {page.relative_to(REPO)} does not name the registry format")
    assert not missing, missing
    # a page for a format of the shared corpus that is not (yet) registered is allowed to be missing:
    # fbx is being written; once its Format is registered the loop above requires docs/formats/fbx.md
    architecture = (DOCS / "architecture.md").read_text(encoding="utf-8")
    assert all(f"formats/{PAGE_OF.get(name, name)}.md" in architecture for name in registered)


def test_documentation_points_inside_the_repository():
    """Docs pages and the source name their sources (specs, other code), not files beside the repository.

    (README.md may say where the shared test corpus lives: the tests read it from there.)"""
    outside = ("../shared", "design.md", "techniques.md", "docs/formats.md", " formats.md", "formats-fbx")
    bad = [f"{p.relative_to(REPO)}: {needle!r}" for p in [*sorted(DOCS.rglob("*.md")), *sorted((REPO / "src").rglob("*.py"))]
           for needle in outside if needle in p.read_text(encoding="utf-8")]
    assert not bad, bad
    named = {m for p in sorted((REPO / "src").rglob("*.py"))
             for m in re.findall(r"\bdocs/[\w./-]+\.md", p.read_text(encoding="utf-8"))}
    assert named and all((REPO / m).is_file() for m in named), sorted(m for m in named if not (REPO / m).is_file())


SHELL_FENCE = re.compile(r"^```(?:sh|bash|console|shell)?[ \t]*\n(.*?)^```[ \t]*$", re.S | re.M)


def animkit_commands(page: Path) -> list[str]:
    """The ``animkit ...`` command lines of a page's shell code blocks (continuations joined, comments, pipes and
    redirections cut off)."""
    out = []
    for block in SHELL_FENCE.findall(page.read_text(encoding="utf-8")):
        for line in block.replace("\\\n", " ").splitlines():
            line = re.sub(r"^\s*\$ ", "", line).strip()
            if line.startswith("animkit "):
                out.append(re.split(r" #| \| |&&| > | 2>|;", line)[0].strip())
    return out


def test_every_animkit_command_in_the_docs_parses(capsys):
    """The commands the README and docs show use options that exist (argparse reads each; nothing runs)."""
    import shlex

    from animkit.cli import build_parser

    commands = [(page, c) for page in PAGES for c in animkit_commands(page)]
    assert len(commands) >= 30, commands
    failed = []
    for page, command in commands:
        try:
            build_parser().parse_args(shlex.split(command)[1:])
        except SystemExit:
            failed.append(f"{page.relative_to(REPO)}: {command}: {capsys.readouterr().err.strip()}")
    assert not failed, "\n".join(failed)
