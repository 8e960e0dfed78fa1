"""``xmlsafe.parse_document`` (number runs cut out by the compiled ``dae_strip`` before expat reads the document)
gives the tree ``parse_xml`` (expat on the whole document, the reference) gives: the same tags, attributes, tails
(but for tails of blanks only, left out) and texts through ``Cut.text``; the same FormatError where the document is
not well-formed; the same Scene, bit for bit, from every corpus file; on corpus documents and on random edits of
them (comments, CDATA, processing instructions, prefixed tags, namespace declarations, quotes and ``>`` in attribute
values, CR line ends, broken markup, words that are not numbers inside the runs)."""

from __future__ import annotations

import math
import random
import re
import struct
import warnings
from fractions import Fraction
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest

import animkit
from animkit.errors import FormatError
from animkit.io.collada import xmlsafe
from helpers import corpus_dir, same_records

pytestmark = pytest.mark.skipif(xmlsafe._STRIP is None, reason="the compiled _numtext.dae_strip is not built")


def corpus_files() -> list[Path]:
    folder = corpus_dir() / "assimp" / "Collada"
    return sorted(p for p in folder.glob("*") if p.suffix.lower() in (".dae", ".zae")) if folder.is_dir() else []


def document(path: Path) -> bytes:
    data = path.read_bytes()
    return xmlsafe.read_zae(data)[0] if data[:4] == b"PK\x03\x04" else data


def outcome(parse, data: bytes) -> object:
    """The tree as (tag, attributes, text, tail) rows in document order, or the FormatError's message and line; a tail
    of blanks only reads as None (``dae_strip`` leaves those between tags out: no code reads a tail)."""
    try:
        got = parse(data)
    except FormatError as err:
        return ("error", str(err), err.line, err.offset)
    root, cut = got if isinstance(got, tuple) else (got, None)
    return [(el.tag, dict(el.attrib), xmlsafe.as_text(cut.text(el)) if cut is not None else el.text or "",
             el.tail if el.tail and el.tail.strip(" \t\r\n") else None) for el in root.iter()]


def runs_cut(data: bytes) -> int:
    got = xmlsafe.parse_document(data)
    root, cut = got
    return 0 if cut is None else sum(isinstance(cut.text(el), bytes) for el in root.iter())


@pytest.mark.parametrize("path", corpus_files(), ids=lambda p: p.name)
def test_corpus_documents_parse_to_the_same_tree(path: Path) -> None:
    data = document(path)
    assert outcome(xmlsafe.parse_document, data) == outcome(xmlsafe.parse_xml, data)


def test_the_big_corpus_documents_have_their_arrays_cut_out() -> None:
    folder = corpus_dir() / "assimp" / "Collada"
    if not (folder / "COLLADA.dae").is_file():
        pytest.skip("no COLLADA corpus")
    # every float_array / int_array / p / v / vcount whose text is numbers and blanks, 64 bytes or more
    for name in ("COLLADA.dae", "duck.dae", "library_animation_clips.dae"):
        data = (folder / name).read_bytes()
        expected = sum(len(m.group(2)) >= xmlsafe.MIN_RUN for m in re.finditer(
            rb"<(float_array|int_array|p|v|vcount)(?:\s[^>]*)?>([0-9eE+\-. \t\r\n]*)</\1>", data))
        assert expected > 0
        assert runs_cut(data) == expected, name


@pytest.mark.parametrize("path", corpus_files(), ids=lambda p: p.name)
def test_corpus_files_load_the_same_scene_with_and_without_the_cut(path: Path, monkeypatch: pytest.MonkeyPatch
                                                                  ) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = animkit.load(path)
        monkeypatch.setattr(xmlsafe, "_STRIP", None)
        whole = animkit.load(path)
    assert same_records(fast, whole)


NUMBERS = "1.5 -2 3e4 +0.25 " * 8

TRICKY = [
    f'<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema"><float_array id="a">{NUMBERS}</float_array>'
    f'</COLLADA>',
    f'<COLLADA><!-- <float_array>{NUMBERS}</float_array> --><p>{NUMBERS}</p></COLLADA>',
    f'<COLLADA><x><![CDATA[<float_array>{NUMBERS}</float_array>]]></x><v>{NUMBERS}</v></COLLADA>',
    f'<COLLADA><?pi <p>{NUMBERS}</p> ?><p a=">" b=\'"<\'>{NUMBERS}</p ></COLLADA>',
    f'<COLLADA xmlns:c="urn:c"><c:float_array>{NUMBERS}</c:float_array></COLLADA>',
    f'<COLLADA xmlns="urn:a"><x xmlns="urn:b"><p>{NUMBERS}</p></x><y xmlns=""><vcount>{NUMBERS}</vcount></y></COLLADA>',
    f'<COLLADA><p>{NUMBERS}<q/></p><p>{NUMBERS}<!--c-->1</p><p>{NUMBERS}&#32;1</p></COLLADA>',
    f'<COLLADA><p>{NUMBERS}</pp></COLLADA>',
    f'<COLLADA><p>{NUMBERS}</p>',
    f'<COLLADA><p>{NUMBERS}\r\n{NUMBERS}\r{NUMBERS}</p><float_array count="2">{NUMBERS}nan</float_array></COLLADA>',
    f'<COLLADA><p/><p >{NUMBERS}</p><p\n>{NUMBERS}</p\n><int_array\tid="i">{NUMBERS}</int_array></COLLADA>',
    f'<COLLADA><p>{NUMBERS}</p></COLLADA><!-- after -->',
    f'<COLLADA a="1" a="2"><p>{NUMBERS}</p></COLLADA>',
    f'<COLLADA><p>{NUMBERS}</p><x:y/></COLLADA>',
    f'<?xml version="1.0" encoding="UTF-8"?>\n<COLLADA><p x="\u00e9">{NUMBERS}</p>\u00e9</COLLADA>',
]


BAD_NAMESPACES = [b'xmlns="http:\x9f//u"', b'xmlns="a<b"', b'xmlns="a&amp;b"', b'xmlns="&#1;"', b'xmlns="a" xmlns="a"',
                  b'xmlns="http://www.w3.org/XML/1998/namespace"', b'xmlns="http://www.w3.org/2000/xmlns/"',
                  b"xmlns='\t'", b'xmlns=""', b'xmlns = "u"', b'xmlns="u"x="1"', b'xmlns="u\xc3\xa9"',
                  b'xmlns="urn:a}b"', b"xmlns='}'", b'xmlns="urn:{a}"']
"""Default namespace declarations the cut leaves out only where expat accepts them (an error in one is expat's;
expat 2.4.5 and later refuse a namespace holding ``}``, the separator ElementTree asks it for)."""


@pytest.mark.parametrize("data", [t.encode("utf-8") for t in TRICKY] + [
    b'<COLLADA ' + ns + b'><p>' + NUMBERS.encode() + b'</p></COLLADA>' for ns in BAD_NAMESPACES])
def test_tricky_documents_parse_to_the_same_tree_or_error(data: bytes) -> None:
    assert outcome(xmlsafe.parse_document, data) == outcome(xmlsafe.parse_xml, data)


EDITS = [b"<!--x-->", b"<![CDATA[<p>]]>", b"<?p q?>", b"<", b">", b"&", b"&amp;", b"\r\n", b"\r", b'"', b"'",
         b"</p>", b"<p>", b"</float_array>", b" xmlns=\"urn:q\"", b" xmlns:q=\"urn:q\"", b"q:", b"x", b"nan", b"1e",
         b"--", b"=", b" a='>'", b"/", b"\t", b"\xc3\xa9", b"\xff", b"]]>", b"-->", b"<!DOCTYPE x>"]


def test_random_edits_of_corpus_documents_parse_to_the_same_tree_or_error() -> None:
    docs = [document(p) for p in corpus_files()]
    if not docs:
        pytest.skip("no COLLADA corpus")
    rng = random.Random(17)
    checked = cut = 0
    for _ in range(300):
        data = bytearray(rng.choice(docs))
        for _ in range(rng.randint(1, 4)):
            at = rng.randrange(len(data))
            if rng.random() < 0.5:  # near a tag, where the lexer decides
                lt = data.find(b"<", at)
                at = lt + rng.randint(0, 12) if lt >= 0 else at
            edit = rng.choice(EDITS)
            data[at:at + (rng.randint(0, 3) if rng.random() < 0.3 else 0)] = edit
        blob = bytes(data)
        assert outcome(xmlsafe.parse_document, blob) == outcome(xmlsafe.parse_xml, blob)
        checked += 1
        cut += runs_cut(blob) > 0 if not isinstance(outcome(xmlsafe.parse_xml, blob), tuple) else 0
    assert checked == 300 and cut >= 25  # and a tenth of the edits leave a readable document with runs cut out


def test_an_element_whose_text_looks_like_the_marker_is_its_own_text() -> None:
    """The marker is random to each document: a text that held another document's marker is read as it is."""
    first = f"<COLLADA><p>{NUMBERS}</p></COLLADA>".encode()
    root, cut = xmlsafe.parse_document(first)
    assert cut is not None
    marker = root.find("p").text
    second = f"<COLLADA><p>{marker}</p><p>{NUMBERS}</p></COLLADA>".encode()
    root2, cut2 = xmlsafe.parse_document(second)
    assert cut2 is not None and cut2.text(root2[0]) == marker and isinstance(cut2.text(root2[1]), bytes)
    assert ET.fromstring(second)[0].text == marker


def random_number_text(rng: random.Random) -> bytes:
    """Words of number bytes, mostly numbers (short and long, exponents, signs, zeros), some not."""
    words = []
    for _ in range(rng.randint(0, 40)):
        kind = rng.random()
        if kind < 0.3:
            word = repr(round(rng.uniform(-1e3, 1e3), rng.randint(0, 8)))
        elif kind < 0.5:  # Python's shortest repr: up to 17 digits, exponents past +-22 (Blender writes these)
            word = repr(rng.uniform(-1, 1) * 10.0 ** rng.randint(-30, 30))
        elif kind < 0.7:
            word = f"{rng.uniform(-1, 1) * 10 ** rng.randint(-30, 30):.{rng.randint(0, 17)}e}"
        elif kind < 0.97:
            word = str(rng.randint(-10**rng.randint(0, 20), 10**rng.randint(0, 20)))
        else:
            word = "".join(rng.choice("0123456789+-.eE") for _ in range(rng.randint(1, 8)))
        words.append(("0" * rng.randint(0, 3) if rng.random() < 0.1 else "") + word)
    blanks = [" ", "\t", "\n", "\r\n", "  ", "\r"]
    text = "".join(w + rng.choice(blanks) for w in words)
    return (rng.choice(["", " ", "\n"]) + text).encode()


EDGE_WORDS = ["9007199254740992", "9007199254740993", "900719925474099.3", "9.007199254740993e15", "1e22", "1e23",
              "1.5e-22", "15e-23", "0.0000000000000000001", "1234567890123456789", "12345678901234567890", "-0",
              "-0.0e-30", "0e400", "1e-400", "1e" + "0" * 500 + "1", "1." + "0" * 450, "+.5", "5.", ".e1", "1e+", "1e-",
              "--1", "1.2.3", "1e5e5", "4.9406564584124654e-324", "1.7976931348623157e308", "2.2250738585072014e-308"]


def test_dae_numbers_reads_exactly_what_decimals_reads() -> None:
    """``_numtext.dae_numbers(data, start, end, integer)`` is ``decimals(data[start:end], False, integer)``, the bytes
    of the result included (and None together), on random number texts and every corpus run."""
    from animkit.io import _numtext

    rng = random.Random(3)
    texts = [random_number_text(rng) for _ in range(3000)] + [w.encode() for w in EDGE_WORDS] + [
        " ".join(EDGE_WORDS).encode()]
    for p in corpus_files():
        data = document(p)
        got = _numtext.dae_strip(data, b"~m~", xmlsafe.MIN_RUN)
        if got is not None:
            runs = memoryview(got[1]).cast("q")
            texts += [data[runs[k]:runs[k + 1]] for k in range(0, len(runs), 2)]
    read = 0
    for text in texts:
        framed = b"<p>" + text + b"</p>"  # (a byte that stops every loop after the run: none compares with the end)
        for integer in (False, True):
            expected = _numtext.decimals(text, False, integer)
            assert _numtext.dae_numbers(framed, 3, 3 + len(text), integer) == expected, (text, integer)
            for data in (text, text + b"5", text + b"."):  # (the end of the data, or one that does not stop them)
                assert _numtext.dae_numbers(data, 0, len(text), integer) == expected, (text, integer)
            read += expected is not None
    assert read > 1000  # (a text with one word that is not a number is None)
    with pytest.raises(ValueError):
        _numtext.dae_numbers(b"1 2", 0, 4, False)


def test_xml_counts_are_the_counts_of_tree_estimate() -> None:
    from animkit.io import _numtext

    rng = random.Random(5)
    blobs = [document(p) for p in corpus_files()]
    blobs += [bytes(rng.choice(b"<>/=\"'a ") for _ in range(rng.randint(0, 50))) for _ in range(500)]
    for blob in blobs:
        assert _numtext.xml_counts(blob) == (blob.count(b"<"), blob.count(b"</"), blob.count(b'="'),
                                             blob.count(b"='"))


def test_dae_numbers_rounds_long_floats_as_decimals_does() -> None:
    """Floats of 16 to 19 digits over the whole exponent range (the Eisel-Lemire path of ``dae_numbers``; subnormal,
    overflowing and halfway cases included): the values ``decimals`` (PyOS_string_to_double) gives, bit for bit."""
    from animkit.io import _numtext

    rng = random.Random(11)
    words = []
    for _ in range(60000):
        kind = rng.random()
        if kind < 0.4:
            words.append(repr(rng.uniform(-1, 1) * 10.0 ** rng.randint(-320, 308)))
        elif kind < 0.7:
            words.append(f"{rng.randint(0, 10**19 - 1)}e{rng.randint(-370, 330)}")
        elif kind < 0.85:  # halfway between two doubles, and next to it
            x = rng.uniform(0.5, 2) * 2.0 ** rng.randint(-1070, 1020)
            mid = (Fraction(x) + Fraction(math.nextafter(x, math.inf))) / 2
            exp10 = math.floor(math.log10(x)) - 18  # 19 digits of the midpoint, and its neighbours
            words.append(f"{round(mid / Fraction(10) ** exp10) + rng.randint(-1, 1)}e{exp10}")
        else:
            words.append(f"{rng.randint(0, 10**rng.randint(16, 19) - 1)}e{rng.randint(-30, 30)}")
    text = " ".join(words).encode()
    expected = _numtext.decimals(text, False, False)
    assert expected is not None and len(expected) == 8 * len(words)
    assert _numtext.dae_numbers(text, 0, len(text), False) == expected


HOSTILE_WORDS = ["1e", "-", ".", "1.e5", "+.5", "-.5e-3", "infinity", "inf", "nan", "0x10", "1_0", "e5", "+", "-.",
                 "1" * 400, "0." + "7" * 398, "1" * 401, "9" * 19 + "." + "9" * 380, "1e99999999999",
                 "-1e99999999999", "1e-99999999999", "-0e99999999999", "1e+0000000000000000000000005",
                 "1" * 19 + "e-343", "1" * 19 + "e-342", "1" * 19 + "e308", "18446744073709551615",
                 "18446744073709551616", "2.4703282292062327e-324", "2.4703282292062328e-324",
                 "1.7976931348623158e308", "1.7976931348623159e308", "2.2250738585072011e-308"]
_PLAIN = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")


def test_dae_numbers_reads_hostile_words_as_float_does() -> None:
    """Each word alone, at the very end of the data and followed by other digits past the range: float()'s value bit
    for bit where the word is a plain decimal of at most 400 bytes, else None (the reference path reads it)."""
    from animkit.io import _numtext

    for word in HOSTILE_WORDS:
        plain = _PLAIN.fullmatch(word) is not None and len(word) <= 400
        expected = struct.pack("d", float(word)) if plain else None
        raw = word.encode()
        for data, start, end in ((raw, 0, len(raw)), (raw + b"7", 0, len(raw)), (b"5 " + raw + b"\r\n9", 1, len(raw) + 4),
                                 (raw + b"<", 0, len(raw)), (b"<" + raw + b"\n<", 1, len(raw) + 2)):
            got = _numtext.dae_numbers(data, start, end, False)
            assert (None if got is None else bytes(got)) == expected, (word, data[:40])


LINES = [
    f'<COLLADA\r\n  xmlns="urn:a"\n  version="1"><p>{NUMBERS}\n{NUMBERS}\r\n{NUMBERS}\r{NUMBERS}\r</p>\n<q/>'
    f'<x\n\txmlns="urn:b"\r\n/><float_array id="f">\r\n{NUMBERS}\n\n</float_array><r\n/><v>{NUMBERS}</v>\r<s/></COLLADA>',
    f'<COLLADA><p>\n{NUMBERS}</p><p>{NUMBERS}\n</p>\n<q/><p>{NUMBERS}\r</p>\r\n<q/></COLLADA>',
]


def test_elements_lines_without_the_original_bytes() -> None:
    """``reader.element_line`` on ``Cut.stripped`` with ``Cut.breaks`` (what the loader keeps once it has let the
    file's bytes go) gives every element's line in the original document: cut-out runs and namespace declarations
    holding LF, CR LF and lone CR line ends; corpus documents, and random line ends put into their runs."""
    from animkit.io.collada.reader import element_line

    docs = [t.encode() for t in LINES + TRICKY] + [document(p) for p in corpus_files()]
    rng = random.Random(5)
    for data in docs[len(LINES) + len(TRICKY):]:  # line ends inside the runs of each corpus document
        runs = [m.span(2) for m in re.finditer(rb"<(float_array|p|v)>([0-9. -]{64,}?)</\1>", data)]
        edited = bytearray(data)
        for start, end in reversed(runs[:40]):
            for _ in range(3):
                at = rng.randrange(start, end)
                if edited[at:at + 1] == b" ":
                    edited[at:at + 1] = rng.choice([b"\n", b"\r\n", b"\r", b" \r \n "])
        docs.append(bytes(edited))
    checked = broken = 0
    for data in docs:
        try:
            root, cut = xmlsafe.parse_document(data)
        except FormatError:  # (the TRICKY documents that are not well-formed)
            continue
        if cut is None:
            continue
        broken += len(cut.breaks) > 0
        els = list(root.iter())
        for el in els[:30] + rng.sample(els, min(len(els), 30)) + els[-5:]:
            assert element_line(root, el, cut.stripped, cut.breaks) == element_line(root, el, data), (el.tag, data[:80])
            checked += 1
    assert checked > 500 and broken >= 10


def test_an_error_found_after_reading_names_the_line_of_the_original() -> None:
    """The file's bytes are let go once its numbers are read: an error the build finds gives the same line as with
    the whole document read, its runs spanning lines (duck.dae with line ends in every run, a reference broken)."""
    folder = corpus_dir() / "assimp" / "Collada"
    if not (folder / "duck.dae").is_file():
        pytest.skip("no COLLADA corpus")
    data = (folder / "duck.dae").read_bytes()
    data = re.sub(rb"(<(?:float_array|p)[^>]*>)([^<]{64,})<", lambda m: m.group(1) + m.group(2).replace(
        b" ", b"\r\n", 20) + b"<", data)
    data = data.replace(b'<instance_geometry url="#LOD3spShape-lib">', b'<instance_node url="#ghost"/>\n'
                        b'<instance_geometry url="#LOD3spShape-lib">', 1)
    line = data[:data.find(b'url="#ghost"')].count(b"\n") + 1
    assert line > 170
    with pytest.raises(FormatError) as fast:
        animkit.io.collada.from_bytes(data, "duck.dae")
    assert xmlsafe.parse_document(data)[1] is not None and "ghost" in str(fast.value), fast.value
    assert fast.value.line == line, fast.value


def test_dae_numbers_reads_the_same_whatever_the_hint() -> None:
    """The size hint (the file's count, not trusted) never changes what ``dae_numbers`` reads: too small (the
    result grows), exact, too large, more than the run could hold, absent (-1, 0, negative) or hostile (10**18,
    2**63 - 1); a hint that is no Python int of 64 bits is refused with an exception."""
    from animkit.io import _numtext

    rng = random.Random(5)
    texts = [random_number_text(rng) for _ in range(300)] + [b"1", b" 7 ", b"1 2 3", b"-0 5 x", b"1" * 40]
    read = 0
    for text in texts:
        for integer in (False, True):
            expected = _numtext.dae_numbers(text, 0, len(text), integer)
            read += expected is not None
            words = len(text.split())
            for hint in {-(2**63), -5, -1, 0, 1, 2, words // 2, words - 1, words, words + 1, 2 * words,
                         len(text) // 2, len(text) // 2 + 1, len(text) // 2 + 2, len(text), 10**18, 2**63 - 1}:
                assert _numtext.dae_numbers(text, 0, len(text), integer, hint) == expected, (text, integer, hint)
    assert read >= 100  # (114 of the 610: the others are left to Python with or without a hint)
    for hint in (1, 2, 3, 4):  # too small, exact, too large: the compiled reader answers, not Python
        assert _numtext.dae_numbers(b"1 2 3</a>", 0, 5, True, hint) == struct.pack("<3q", 1, 2, 3)
    for bad in ("3", 1.5, None, b"3"):
        with pytest.raises(TypeError):
            _numtext.dae_numbers(b"1 2", 0, 3, False, bad)
    for big in (2**63, -(2**63) - 1, 10**30):
        with pytest.raises(OverflowError):
            _numtext.dae_numbers(b"1 2", 0, 3, False, big)
    with pytest.raises(TypeError):
        _numtext.dae_numbers(b"1 2", 0, 3, False, 2, 3)


HINTED = ('<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1"><library_geometries>'
          '<geometry id="g"><mesh><source id="s"><float_array id="a"{count}>{floats}</float_array>'
          '<technique_common><accessor source="#a" count="{vertices}" stride="3"><param name="X" type="float"/>'
          '<param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>'
          '<vertices id="v"><input semantic="POSITION" source="#s"/></vertices>'
          '<triangles count="{triangles}"><input semantic="VERTEX" source="#v" offset="0"/><p>{p}</p></triangles>'
          '</mesh></geometry></library_geometries><library_visual_scenes><visual_scene id="vs"><node id="n">'
          '<instance_geometry url="#g"/></node></visual_scene></library_visual_scenes><scene>'
          '<instance_visual_scene url="#vs"/></scene></COLLADA>')


@pytest.mark.parametrize("count", ["", ' count="300"', ' count="299"', ' count="1"', ' count="0"', ' count="301"',
                                   ' count="100000"', ' count="1000000000000000000"', ' count=" 300"',
                                   ' count="3e2"', ' count="-300"', ' count="&#51;00"'])
@pytest.mark.parametrize("triangles", ["100", "99", "1", "0", "101", "1000000000000000000", "x"])
def test_collada_loads_the_same_with_and_without_the_size_hints(count: str, triangles: str, tmp_path: Path,
                                                                monkeypatch: pytest.MonkeyPatch) -> None:
    """A ``float_array`` ``count`` and a ``<triangles count>`` that are right, too small, too large, absent or hostile
    size ``dae_numbers``' result only: the scene, or the error, is the one read without the hints."""
    rng = random.Random(len(count) * 31 + len(triangles))
    floats = " ".join(f"{rng.uniform(-9, 9):.4f}" for _ in range(300))
    p = " ".join(str(rng.randrange(100)) for _ in range(300))
    path = tmp_path / "hinted.dae"
    path.write_text(HINTED.format(count=count, floats=floats, vertices=100, triangles=triangles, p=p))
    assert runs_cut(path.read_bytes()) == 2

    def load() -> object:
        try:
            return animkit.load(path)
        except FormatError as err:
            return ("error", str(err), err.line)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hinted = load()
        numbers = xmlsafe._NUMBERS
        assert numbers is not None
        monkeypatch.setattr(xmlsafe, "_NUMBERS", lambda data, start, end, integer, hint: numbers(data, start, end,
                                                                                                   integer))
        plain = load()
    if isinstance(plain, tuple):
        assert hinted == plain
    else:
        assert same_records(hinted, plain)


def test_blank_tails_between_tags_are_left_out_and_lines_kept() -> None:
    """``dae_strip`` leaves out a tail of blanks that runs from an end tag or an empty-element tag to the next start
    or end tag (LF, CR LF, lone CR: each line end kept in ``breaks``), and nothing else: a text of blanks after a start
    tag, and a tail that reaches a comment, CDATA section, processing instruction or other text, stay."""
    from animkit.io.collada.reader import element_line

    data = (b'<COLLADA>\n  <a/>\r\n  <b>x</b> \r <c> </c><d/> <!--k--> <e/>\t<?p q?><f/> y <g/>'
            b'<![CDATA[z]]><h/>\n</COLLADA>')
    root, cut = xmlsafe.parse_document(data)
    assert cut is not None
    assert cut.stripped == (b'<COLLADA>\n  <a/><b>x</b><c> </c><d/> <!--k--> <e/>\t<?p q?><f/> y <g/>'
                            b'<![CDATA[z]]><h/></COLLADA>')
    assert list(memoryview(cut.breaks).cast("q")) == [16, 1, 24, 1, cut.stripped.index(b"</COLLADA>"), 1]
    whole = xmlsafe.parse_xml(data)
    for el, ref in zip(root.iter(), whole.iter(), strict=True):
        assert (el.tag, el.text) == (ref.tag, ref.text)
        assert el.tail == (ref.tail if el.tag in ("d", "e", "f", "g") else None)
        assert element_line(root, el, cut.stripped, cut.breaks) == element_line(whole, ref, data)
