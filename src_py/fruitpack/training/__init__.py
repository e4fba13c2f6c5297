"""Training of the shipped models (data from the simulation, seeds from 1,000,000 up)."""

from collections.abc import Sequence


def crate_provenance(trained_in: Sequence[float] | None, what: str = "training scenes") -> str:
    """A model card's line on the crate its data came from, against workcell.yaml's now (a
    record without one predates the record of it: the crate then is assumed unchanged)."""
    from fruitpack.workcell import crate

    rounded = lambda v: [round(float(x), 4) for x in v]  # noqa: E731
    now = rounded(crate().inner_size)
    then = now if trained_in is None else rounded(trained_in)
    size = lambda v: " x ".join(f"{x:.2f}" for x in v) + " m"  # noqa: E731
    line = f"{what} in a crate of {size(then)} inside"
    if then == now:
        return line + ", as workcell.yaml's"
    return line + f"; workcell.yaml's is now {size(now)}: not retrained for it"
