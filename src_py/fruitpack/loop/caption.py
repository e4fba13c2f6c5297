"""The loop's state as rviz shows it: a caption above the crate from the loop's state line
("STATE: note"), the state on the first line and the note wrapped below it, so that a long
note (a refused plan's reason) stays readable in the 3D view."""

from __future__ import annotations

import textwrap

import numpy as np

WIDTH = 48  # characters a line: about the crate's width at rviz's default text height
MAX_LINES = 4  # the state and three lines of its note; the rest is cut with an ellipsis


def state_caption(line: str, width: int = WIDTH, max_lines: int = MAX_LINES) -> str:
    """'GO_TO_VIEW: view top: best grasp scores 0.41 ...' -> 'GO_TO_VIEW\\nview top: best ...'."""
    state, _, note = line.partition(":")
    lines = [state.strip() or "?"]
    lines += textwrap.wrap(note.strip(), width) if note.strip() else []
    if len(lines) > max_lines:
        lines = lines[: max_lines - 1] + [lines[max_lines - 1][: width - 3].rstrip() + "..."]
    return "\n".join(lines)


def caption_position(crate_center_xy, crate_inner_size, height: float = 0.25) -> np.ndarray:
    """Where the caption floats: `height` above the rim of the crate's edge away from the tray (-y), clear of
    the arm's usual views (workcell.yaml's crate: centre x y, inner size x y z; it stands on z = 0)."""
    (x, y), size = np.asarray(crate_center_xy, float)[:2], np.asarray(crate_inner_size, float)
    return np.array([x, y - size[1] / 2.0, size[2] + height])
