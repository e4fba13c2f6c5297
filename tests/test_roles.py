"""Installs per role (`make setup ROLE=rt|gpu`): the rt machine's Python nodes import no torch
and no ONNX Runtime, and the gpu machine's no MuJoCo. Each node's imports (every import
statement of its script, at any depth, and all that they import in turn) run in a fresh
interpreter in which the other role's packages cannot be imported."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rospy")

SRC = Path(__file__).resolve().parents[1] / "catkin_ws" / "src"
RT_NODES = [
    "fruitpack_sim/scripts/sim_node",
    "fruitpack_bringup/scripts/picking_loop",
    "fruitpack_bringup/scripts/episode_recorder",
    "fruitpack_bringup/scripts/shift_operator",
    "fruitpack_bringup/scripts/hand_eye_calibrator",
    "fruitpack_bringup/scripts/diagnostics_aggregator",
    "fruitpack_bringup/scripts/workcell_markers",
    "fruitpack_description/scripts/hand_eye_publisher",
]
GPU_NODES = [
    "fruitpack_grasping/scripts/grasp_detector",
    "fruitpack_perception/scripts/grading_node",
    "fruitpack_perception/scripts/grid_detector",
    "fruitpack_perception/scripts/next_best_view",
    "fruitpack_perception/scripts/segmentation_node",
]
BLOCKER = """
import importlib.abc, sys
class Absent(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in {blocked!r}:
            raise ImportError(f"{{name}} is not installed for this role")
sys.meta_path.insert(0, Absent())
"""


def import_lines(script: Path) -> str:
    tree = ast.parse(script.read_text(), str(script))
    nodes = [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]
    return "\n".join(ast.unparse(n) for n in nodes)


def imports_without(script: Path, blocked: set) -> subprocess.CompletedProcess:
    code = BLOCKER.format(blocked=sorted(blocked)) + import_lines(script)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_the_blocker_blocks():
    out = subprocess.run(
        [sys.executable, "-c", BLOCKER.format(blocked=["onnxruntime"]) + "import onnxruntime"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode != 0 and "not installed for this role" in out.stderr


@pytest.mark.parametrize("node", RT_NODES)
def test_an_rt_node_needs_no_torch_or_onnxruntime(node):
    out = imports_without(SRC / node, {"torch", "onnxruntime", "onnx", "onnxscript"})
    assert out.returncode == 0, out.stderr[-2000:]


@pytest.mark.parametrize("node", GPU_NODES)
def test_a_gpu_node_needs_no_simulation(node):
    out = imports_without(SRC / node, {"mujoco", "torch"})
    assert out.returncode == 0, out.stderr[-2000:]
