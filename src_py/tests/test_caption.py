import pytest

from fruitpack.loop.caption import caption_position, state_caption


def test_the_state_leads_and_the_note_wraps_under_it():
    text = state_caption("GO_TO_VIEW: view top: best grasp scores 0.41 (< 0.5): the next view first", width=30)
    lines = text.split("\n")
    assert lines[0] == "GO_TO_VIEW"
    assert all(len(x) <= 30 for x in lines) and len(lines) == 4
    assert " ".join(lines[1:]) == "view top: best grasp scores 0.41 (< 0.5): the next view first"


def test_a_long_note_is_cut_with_an_ellipsis_and_a_bare_state_stays_one_line():
    text = state_caption("PLAN_GRASP: " + "word " * 100, width=20, max_lines=4)
    lines = text.split("\n")
    assert len(lines) == 4 and lines[-1].endswith("...") and len(lines[-1]) <= 20
    assert state_caption("DONE") == "DONE" and state_caption("") == "?"


def test_the_caption_floats_above_the_crates_edge_away_from_the_tray():
    p = caption_position([0.5, 0.0], [0.4, 0.3, 0.1], height=0.25)  # workcell.yaml's crate keys
    assert p == pytest.approx([0.5, -0.15, 0.35])
