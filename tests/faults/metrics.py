"""Figures the fault scenarios measure (the worst stop after a fault), printed with the
scenario list at the end of the run (conftest.py)."""

WORST = {}  # name -> (value, unit, what)


def worst(name: str, value: float, unit: str, what: str = ""):
    if name not in WORST or value > WORST[name][0]:
        WORST[name] = (value, unit, what)
