"""The cell's diagnostics aggregator: statuses grouped by node and rolled up, a silent node
turned STALE after the timeout, an expected node that never reported shown STALE."""

import pytest

from fruitpack.diagnostics import ERROR, OK, ROOT, STALE, WARN, Aggregator, Status


def levels(report):
    return {r.path: r.level for r in report}


def test_checks_roll_up_to_their_node_and_the_nodes_to_the_cell():
    agg = Aggregator(["segmentation", "planner"], timeout=1.5)
    agg.add([Status("segmentation: model", OK, "fruit_seg.onnx loaded")], now=10.0)
    agg.add([Status("segmentation: latency", WARN, "120 ms a frame (limit 100)")], now=10.0)
    agg.add([Status("planner: requests", OK, "12 plans")], now=10.2)
    report = agg.report(now=10.5)
    got = levels(report)
    assert got[f"{ROOT}/segmentation"] == WARN and got[f"{ROOT}/segmentation/model"] == OK
    assert got[f"{ROOT}/planner"] == OK and got[ROOT] == WARN
    seg = next(r for r in report if r.path == f"{ROOT}/segmentation")
    assert seg.message == "latency: 120 ms a frame (limit 100)"


def test_a_node_that_stops_reporting_is_stale_after_the_timeout_and_an_error_is_named():
    agg = Aggregator(["segmentation", "planner"], timeout=1.5)
    agg.add([Status("segmentation: model", OK, "loaded"), Status("planner: requests", OK, "ok")], now=0.0)
    assert levels(agg.report(now=1.4))[ROOT] == OK
    agg.add([Status("planner: requests", OK, "ok")], now=1.4)
    report = agg.report(now=1.6)  # segmentation silent for 1.6 s
    got = levels(report)
    assert got[f"{ROOT}/segmentation"] == STALE and got[f"{ROOT}/segmentation/model"] == STALE
    assert got[f"{ROOT}/planner"] == OK and got[ROOT] == STALE
    assert "segmentation" in report[0].message
    agg.add([Status("planner: requests", ERROR, "the last 3 plans failed")], now=1.7)
    top = agg.report(now=1.7)[0]
    assert top.level == STALE and "planner" in top.message and "segmentation" in top.message


def test_an_expected_node_that_never_reported_is_stale_and_unknown_ones_are_kept():
    agg = Aggregator(["/grid_detector"], timeout=1.0)
    agg.add([Status("cloud_fusion: requests", OK, "fine")], now=5.0)
    got = levels(agg.report(now=5.1))
    assert got[f"{ROOT}/grid_detector"] == STALE and got[f"{ROOT}/cloud_fusion"] == OK
    with pytest.raises(ValueError):
        Aggregator(timeout=0)
