from fruitpack.loop.metrics import outcome
from fruitpack.loop.reflex import ReflexWatch


def test_a_reflex_is_seen_once_and_named_for_the_motion():
    w = ReflexWatch()
    start = w.count
    assert not w.update(2) and not w.since(start)  # MOVE
    assert w.update(4, cartesian_reflex=True) and not w.update(4, cartesian_reflex=True)
    assert w.in_reflex and w.since(start) and w.count == 1
    reason = w.reason("grasp trajectory")
    assert reason == "collision reflex (cartesian_reflex) during the grasp trajectory"
    # the loop's attempt line with this reason is a reflex failure, whatever else it says
    assert (
        outcome(
            {
                "placed": False,
                "closed": False,
                "held": False,
                "dropped": False,
                "reason": f"execute_grasp: {reason}; recovered",
            }
        )
        == "reflex"
    )
    w.update(2)  # recovered
    assert not w.in_reflex and not w.since(w.count)
