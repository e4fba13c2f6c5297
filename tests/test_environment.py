"""The venv sees Debian's ROS modules and the pinned Python stack together in one process."""

import subprocess
import sys


def test_ros_and_ml_stack_import_together_with_numpy_1():
    code = (
        "import numpy, rospy, tf2_ros, cv2, torch, mujoco, onnxruntime\n"
        "from fruitpack import _core\n"
        "assert numpy.__version__.startswith('1.'), numpy.__version__\n"
        "import numpy as np\n"
        "t = torch.from_numpy(np.ones(3))\n"  # torch and numpy 1.x interoperate
        "assert float(t.sum()) == 3.0\n"
        "print(numpy.__version__, cv2.__version__, torch.__version__, mujoco.__version__, onnxruntime.__version__)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[0].startswith("1.")


def test_cli_is_on_the_path_and_lists_subcommands():
    out = subprocess.run(["fruitpack", "--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    for sub in ("gen-urdf", "info", "bench", "demo"):
        assert sub in out.stdout


def test_urdf_check_passes_on_a_clean_checkout():
    out = subprocess.run(["fruitpack", "gen-urdf", "--check"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr


def test_ros_setup_files_do_not_shadow_the_venv_packages():
    """ROS nodes run with the catkin devel environment (rostest, roslaunch): the venv's numpy
    must still win over Debian's."""
    from fruitpack import paths

    setup = paths.REPO_ROOT / "catkin_ws" / "devel" / "setup.bash"
    cmd = f"source {setup} && {sys.executable} -c 'import numpy; print(numpy.__version__, numpy.__file__)'"
    out = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    version, location = out.stdout.split()
    assert version.startswith("1.") and location.startswith(sys.prefix), out.stdout
