"""Grasps from recorded frames alone (fruitpack detect-grasps): frames sim-snapshot wrote, no sim
and no robot running; the grasp it picks holds in the free-floating hand's trial on the same
scene, and bad inputs are refused with what is wrong."""

import json
import subprocess
import sys

import cv2
import numpy as np
import pytest

from fruitpack.evaluation.grasp_trial import FreeHandTrial
from fruitpack.grasping.offline import detect, read_frames
from fruitpack.sim.snapshot import take_snapshot
from fruitpack.sim.world import SimWorld

SEED = 702


@pytest.fixture(scope="module")
def snapshot(tmp_path_factory):
    out = tmp_path_factory.mktemp("snap")
    take_snapshot("apple", 10, SEED, out, robot="free_hand")
    return out


def test_a_grasp_from_sim_snapshot_frames_holds_in_the_free_hand_trial(snapshot):
    pose = np.asarray(json.loads((snapshot / "scene.json").read_text())["camera"]["pose_world_optical"])
    frames = read_frames(snapshot / "colour.png", snapshot / "depth.png", snapshot / "camera_info.yaml", pose)
    result = detect(frames)
    assert result["success"] and result["grasps"], result["message"]
    # the fruit the chosen instance shows most of, by the sim's true instance image
    truth = cv2.imread(str(snapshot / "instances.png"), cv2.IMREAD_UNCHANGED)
    counts = np.bincount(truth[result["_instances"] == result["target_id"]].ravel(), minlength=11)
    counts[0] = 0
    target = int(np.argmax(counts)) - 1
    assert counts.max() > 200 and target >= 0
    best = result["_detection"].selection.grasps
    world = SimWorld.build("apple", 10, SEED, robot="free_hand")
    try:
        world.settle()
        trial = FreeHandTrial(world).run(pose @ best.poses[0], float(best.widths[0]), target)
    finally:
        world.close()
    assert trial.success, trial


def test_detect_grasps_writes_spec_json_and_refuses_mismatched_frames(snapshot, tmp_path):
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "fruitpack.cli",
            "detect-grasps",
            "--color",
            str(snapshot / "colour.png"),
            "--depth",
            str(snapshot / "depth.png"),
            "--camera-info",
            str(snapshot / "camera_info.yaml"),
            "--camera-pose",
            str(snapshot / "camera_pose.yaml"),
            "--out",
            str(tmp_path / "g"),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert {"grasps", "latency_ms"} <= set(result) and len(result["grasps"][0]["pose"]) == 7
    assert (tmp_path / "g" / "grasps.png").stat().st_size > 0
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((10, 10), np.uint16))
    bad = subprocess.run(
        [
            sys.executable,
            "-m",
            "fruitpack.cli",
            "detect-grasps",
            "--color",
            str(snapshot / "colour.png"),
            "--depth",
            str(small),
            "--camera-info",
            str(snapshot / "camera_info.yaml"),
            "--out",
            str(tmp_path / "b"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 1 and "sizes differ" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
