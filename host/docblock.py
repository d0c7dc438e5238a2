"""A generated block inside a hand-written document: the text between one begin marker and
one end marker (``<!-- x:begin -->`` ... ``<!-- x:end -->``) that a script rewrites, the
rest of the page staying as its authors wrote it.

    BEGIN, END = "<!-- bench-sim:begin -->", "<!-- bench-sim:end -->"
    docblock.write_block(Path("docs/sim.md"), BEGIN, END, f"\\n{table}\\n", tool="bench-sim")

The block is replaced verbatim: the caller's ``inner`` carries the newlines it wants after
the begin marker and before the end marker. Standard library only, so that scripts run
with the system ``python3`` can load this file by its path.
"""

from __future__ import annotations

from pathlib import Path


class DocBlockError(ValueError):
    """The text has not exactly one begin marker followed by exactly one end marker."""


def _only(text: str, marker: str) -> int:
    """Where ``marker`` is in ``text``, -1 when absent, -2 when more than once (overlaps count)."""
    at = text.find(marker)
    return -2 if at >= 0 and text.find(marker, at + 1) >= 0 else at


def _inner_span(text: str, begin: str, end: str) -> tuple[int, int]:
    b, e = _only(text, begin), _only(text, end)
    if b == -1 or e == -1:
        raise DocBlockError(f"no {begin} ... {end} pair: add it where the generated block goes")
    if b == -2 or e == -2:
        raise DocBlockError(f"{begin} or {end} is there more than once: keep exactly one pair")
    if e < b + len(begin):
        raise DocBlockError(f"{end} comes before {begin}: put the begin marker first")
    return b + len(begin), e


def inner_text(text: str, begin: str, end: str) -> str:
    """What lies between the markers, verbatim."""
    a, b = _inner_span(text, begin, end)
    return text[a:b]


def splice(text: str, begin: str, end: str, inner: str) -> str:
    """``text`` with what lies between the markers replaced by ``inner``, verbatim."""
    a, b = _inner_span(text, begin, end)
    if begin in inner or end in inner:  # the next run would find two pairs and refuse
        raise DocBlockError(f"the generated text itself contains {begin} or {end}")
    return text[:a] + inner + text[b:]


def _text_of(doc: Path, begin: str, end: str, tool: str) -> str:
    try:
        return doc.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SystemExit(f"{tool}: {doc}: no such file; pass the document that holds the "
                         f"{begin} ... {end} pair") from None


def read_block(doc: Path, begin: str, end: str, tool: str) -> str:
    """The block's current text; a missing file or bad markers end the run with one line."""
    try:
        return inner_text(_text_of(doc, begin, end, tool), begin, end)
    except DocBlockError as err:
        raise SystemExit(f"{tool}: {doc}: {err}") from None


def spliced(doc: Path, begin: str, end: str, inner: str, tool: str) -> tuple[str, str]:
    """The text of ``doc`` now, and with its block replaced by ``inner`` (for a --check that
    compares without writing); refusals as write_block's."""
    text = _text_of(doc, begin, end, tool)
    try:
        return text, splice(text, begin, end, inner)
    except DocBlockError as err:
        raise SystemExit(f"{tool}: {doc}: {err}") from None


def write_block(doc: Path, begin: str, end: str, inner: str, tool: str) -> bool:
    """Replace the block of ``doc`` by ``inner``; writes (and returns True) only on a change.
    A missing file or bad markers end the run with one line naming ``tool`` and ``doc``."""
    text, new = spliced(doc, begin, end, inner, tool)
    if new == text:
        return False
    doc.write_text(new, encoding="utf-8")
    return True
