"""Text a submission controls is shown, never obeyed: terminals, CSV cells, JSON."""

import json

from cgfs.safetext import csv_cell, visible


def test_escape_sequences_are_written_out():
    attack = "\x1b[2J\x1b]0;pwned\x07score 4/4\rfake\b"
    shown = visible(attack)
    assert "\x1b" not in shown and "\x07" not in shown and "\r" not in shown and "\b" not in shown
    assert shown == "\\x1b[2J\\x1b]0;pwned\\x07score 4/4\\x0dfake\\x08"


def test_c1_controls_and_bidi_overrides_are_written_out():
    assert visible("a\x9bb\u202ec\u2028") == "a\\x9bb\\u202ec\\u2028"


def test_newlines_and_tabs_stay_unless_one_line_is_asked_for():
    assert visible("a\n\tb") == "a\n\tb"
    assert visible("a\n\tb", newlines=False) == "a\\n\\tb"


def test_lone_surrogates_are_replaced_and_the_result_encodes():
    shown = visible("bad \udcff char")
    assert shown == "bad \ufffd char"
    shown.encode("utf-8")  # would raise UnicodeEncodeError with the surrogate
    assert json.loads(json.dumps(shown, ensure_ascii=False)) == shown


def test_non_text_is_shown_as_text_and_long_text_is_cut_with_a_mark():
    assert visible(12) == "12"
    assert visible("x" * 10, limit=4) == "xxxx[... 6 more characters]"


def test_formula_cells_are_neutralised_and_ordinary_ones_kept():
    for cell in ("=HYPERLINK(\"x\")", "+1", "-2+3", "@SUM(A1)"):
        assert csv_cell(cell) == "'" + cell
    assert csv_cell("Zoë Müller") == "Zoë Müller"
    assert csv_cell("a\nb") == "a\\nb"
    assert csv_cell("\t=1") == "\\t=1"
