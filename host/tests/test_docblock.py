"""cinegen.docblock: the generated block between one begin and one end marker is replaced
verbatim, the rest of the page byte for byte kept, and any other marker layout refused.
The truth the properties check against is built with str.count / str.partition, not with
the module's own search."""

from __future__ import annotations

import os
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cinegen.docblock import DocBlockError, inner_text, read_block, splice, spliced, write_block

B, E = "<!-- x:begin -->", "<!-- x:end -->"

# Pieces that join into near-markers and, now and then, into whole ones.
_PIECES = ["a", "\n", " ", "|", "<!-- ", " -->", "<!--", "-->", "x:", "begin", "end", "<!-- x:begin", "x:end -->"]
texts = st.lists(st.sampled_from(_PIECES), max_size=30).map("".join)
free = texts.filter(lambda t: B not in t and E not in t)  # no whole marker inside


def _well_formed(t: str) -> bool:
    return t.count(B) == 1 and t.count(E) == 1 and t.index(B) + len(B) <= t.index(E)


@given(free, free, free, free)
def test_outside_kept_inside_replaced(head, old, tail, new):
    doc = head + B + old + E + tail
    if not _well_formed(doc):  # the joins made a marker across a boundary
        return
    out = splice(doc, B, E, new)
    assert out == head + B + new + E + tail
    assert inner_text(out, B, E) == new


@given(free, free, free, free)
def test_splicing_twice_changes_nothing_more(head, old, tail, new):
    doc = head + B + old + E + tail
    if not _well_formed(doc):
        return
    once = splice(doc, B, E, new)
    assert splice(once, B, E, new) == once


@settings(max_examples=500)
@given(texts, free)
def test_any_layout_but_one_pair_in_order_is_refused(text, new):
    if _well_formed(text):
        head, _, rest = text.partition(B)
        _, _, tail = rest.partition(E)
        assert splice(text, B, E, new) == head + B + new + E + tail
    else:
        with pytest.raises(DocBlockError):
            splice(text, B, E, new)


def test_exact_values():
    doc = "# Bench\n\nprose\n\n<!-- x:begin -->\n| old |\n<!-- x:end -->\n\nmore prose\n"
    assert splice(doc, B, E, "\n| a | b |\n|---|---|\n") == (
        "# Bench\n\nprose\n\n<!-- x:begin -->\n| a | b |\n|---|---|\n<!-- x:end -->\n\nmore prose\n")
    assert splice(doc, B, E, "") == "# Bench\n\nprose\n\n<!-- x:begin --><!-- x:end -->\n\nmore prose\n"
    assert splice(doc, B, E, "\n\nt") == "# Bench\n\nprose\n\n<!-- x:begin -->\n\nt<!-- x:end -->\n\nmore prose\n"
    assert inner_text(doc, B, E) == "\n| old |\n"


@pytest.mark.parametrize("doc, says", [
    ("no markers\n", "no <!-- x:begin --> ... <!-- x:end --> pair: add it where the generated block goes"),
    (f"{B}\nonly the begin\n", "no <!-- x:begin --> ... <!-- x:end --> pair"),
    (f"{E}\n{B}\n", "<!-- x:end --> comes before <!-- x:begin -->: put the begin marker first"),
    (f"{B}\n{E}\n{B}\n{E}\n", "is there more than once: keep exactly one pair"),
    (f"{B}\n{B}\n{E}\n", "is there more than once"),
])
def test_bad_layouts_say_what_to_do(doc, says):
    with pytest.raises(DocBlockError, match=re.escape(says)):
        splice(doc, B, E, "\nnew\n")


def test_an_end_marker_inside_the_begin_marker_is_not_an_end():
    with pytest.raises(DocBlockError):
        splice("<!-- a -->\nx\n", "<!-- a -->", "-->", "\ny\n")


def test_generated_text_holding_a_marker_is_refused():
    # it would leave two pairs, which the next run refuses
    with pytest.raises(DocBlockError, match="the generated text itself contains"):
        splice(f"{B}\n{E}\n", B, E, f"\n{E}\n")


def test_write_block_writes_only_a_change(tmp_path):
    doc = tmp_path / "bench.md"
    doc.write_text(f"# B\n\n{B}\nold\n{E}\n", encoding="utf-8")
    assert write_block(doc, B, E, "\nnew\n", "bench-x") is True
    assert doc.read_text(encoding="utf-8") == f"# B\n\n{B}\nnew\n{E}\n"
    os.utime(doc, ns=(0, 0))
    assert write_block(doc, B, E, "\nnew\n", "bench-x") is False
    assert doc.stat().st_mtime_ns == 0  # not rewritten
    assert read_block(doc, B, E, "bench-x") == "\nnew\n"


def test_spliced_gives_both_texts_and_writes_nothing(tmp_path):  # a --check compares them
    doc = tmp_path / "params.md"
    doc.write_text(f"{B}\nold\n{E}\n", encoding="utf-8")
    assert spliced(doc, B, E, "\nnew\n", "gen_params") == (f"{B}\nold\n{E}\n", f"{B}\nnew\n{E}\n")
    assert doc.read_text(encoding="utf-8") == f"{B}\nold\n{E}\n"


def test_a_missing_pair_is_one_line_naming_tool_file_and_fix(tmp_path):
    doc = tmp_path / "bench.md"
    doc.write_text("# B\n\nno block here\n", encoding="utf-8")
    with pytest.raises(SystemExit) as exc:
        write_block(doc, B, E, "\nnew\n", "bench-x")
    assert str(exc.value) == (f"bench-x: {doc}: no <!-- x:begin --> ... <!-- x:end --> pair: "
                              "add it where the generated block goes")
    assert doc.read_text(encoding="utf-8") == "# B\n\nno block here\n"  # nothing appended
    with pytest.raises(SystemExit) as exc:
        read_block(doc, B, E, "bench-x")
    assert str(exc.value).startswith(f"bench-x: {doc}: no <!-- x:begin -->")


def test_a_missing_file_is_one_line_and_not_created(tmp_path):
    doc = tmp_path / "absent.md"
    with pytest.raises(SystemExit) as exc:
        write_block(doc, B, E, "\nnew\n", "bench-x")
    assert str(exc.value) == (f"bench-x: {doc}: no such file; pass the document that holds the "
                              "<!-- x:begin --> ... <!-- x:end --> pair")
    assert "\n" not in str(exc.value)
    assert not doc.exists()
