"""The views one look of the picking loop goes through, in order: the predefined views, each
next-best-view choice put right after the view it was made on (at most `max_nbv` a look), and,
once every view was tried, back to the view whose best grasp was the best of the weak ones
(scored under the minimum) when weak grasps may be taken."""

from __future__ import annotations

from collections.abc import Sequence


class ViewQueue:
    def __init__(
        self,
        views: Sequence[str] = (),
        take_weak: bool = True,
        max_nbv: int = 0,
        order: Sequence[tuple[str, bool]] | None = None,
    ):
        """views: the predefined order; or `order`: (view, accept weak grasps there) pairs."""
        self._order: list[tuple[str, bool]] = list(order) if order is not None else [(v, False) for v in views]
        self._next = 0
        self.take_weak = take_weak
        self.nbv_left = max_nbv
        self.visited: list[str] = []  # every view taken, oldest first (a view gone back to twice)
        self.weak: list[tuple[float, str]] = []  # (best score, view) of views with only weak grasps

    def __iter__(self):
        return self

    def __next__(self) -> tuple[str, bool]:
        """The next view and whether a weak grasp is taken there; a predefined view that a
        next-best-view choice already took is passed over."""
        while True:
            if self._next == len(self._order):
                if not (self.weak and self.take_weak and not self._order[-1][1]):
                    raise StopIteration
                self._order.append((self.best_weak(), True))
            view, accept_weak = self._order[self._next]
            self._next += 1
            if view in self.visited and not accept_weak:
                continue
            self.visited.append(view)
            return view, accept_weak

    @property
    def used(self) -> int:
        return len(self.visited)

    def insert_next(self, view: str | None) -> bool:
        """Next-best-view's choice goes right after the current view, while the look has choices
        left; a visited view or none is not taken. True when it was put in."""
        if not view or view in self.visited or self.nbv_left <= 0:
            return False
        self.nbv_left -= 1
        self._order.insert(self._next, (view, False))
        return True

    def add_weak(self, score: float, view: str) -> None:
        self.weak.append((score, view))

    def best_weak(self) -> str | None:
        return max(self.weak)[1] if self.weak else None
