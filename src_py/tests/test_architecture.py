"""The package's layering, checked on its imports (every import statement, at any depth of a
module, found by parsing): the ROS-free core imports no ROS client library, and the runtime
packages import nothing that measures, generates data or trains."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "fruitpack"
ROS_MODULES = {
    "rospy",
    "rosgraph",
    "actionlib",
    "tf2_ros",
    "roslaunch",
    "rosbag",
    "rosservice",
    "fruitpack_msgs",
    "dynamic_reconfigure",
}
RUNTIME = ["robot", "vision", "nbv", "grasping", "grading", "loop", "motion.py", "workcell.py"]
NOT_RUNTIME = {"sim", "datasets", "training", "experiments", "evaluation"}


def imports(path: Path):
    """(line, module) of every import in the file; a relative import is resolved to fruitpack's."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield from ((node.lineno, a.name) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                raise AssertionError(f"{path}:{node.lineno}: relative import (the package imports absolutely)")
            yield node.lineno, node.module
            if node.module == "fruitpack":  # `from fruitpack import sim`
                yield from ((node.lineno, f"fruitpack.{a.name}") for a in node.names)


def files(*parts):
    for part in parts:
        p = PACKAGE / part
        yield from ([p] if p.is_file() else sorted(p.rglob("*.py")))


def test_the_parser_sees_imports_inside_functions(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("def f():\n    import rospy\n    from fruitpack import sim\n")
    assert {m for _, m in imports(f)} == {"rospy", "fruitpack", "fruitpack.sim"}


def test_no_module_of_the_package_imports_ros():
    found = [
        f"{f.relative_to(PACKAGE)}:{line} {m}"
        for f in files(".")
        for line, m in imports(f)
        if m.split(".")[0] in ROS_MODULES
    ]
    assert not found, found


def test_only_the_command_line_reaches_the_catkin_workspaces_python():
    found = [
        f"{f.relative_to(PACKAGE)}:{line}"
        for f in files(".")
        for line, m in imports(f)
        if m.split(".")[0] == "fruitpack_ros" and f.parent.name != "commands"
    ]
    assert not found, found


@pytest.mark.parametrize("part", RUNTIME)
def test_runtime_packages_import_no_simulation_data_training_or_evaluation(part):
    found = [
        f"{f.relative_to(PACKAGE)}:{line} {m}"
        for f in files(part)
        for line, m in imports(f)
        if m.startswith("fruitpack.") and m.split(".")[1] in NOT_RUNTIME
    ]
    assert not found, found


def test_the_grasp_generators_do_not_import_their_registry():
    for name in ("generators.py", "geometric.py", "network.py"):
        assert all(m != "fruitpack.grasping.registry" for _, m in imports(PACKAGE / "grasping" / name)), name


MAX_LINES = 400  # a module longer than this holds more than one concept (issue 27)


def test_no_module_of_the_package_is_longer_than_400_lines():
    long = {str(f.relative_to(PACKAGE)): n for f in files(".") if (n := len(f.read_text().splitlines())) > MAX_LINES}
    assert not long, f"split these modules: {long}"


# Where the YAML may be read: the command line, and the builders of settings a node or the CLI
# passes down (issue 27: one route per parameter).
CONFIG_READERS = {"config.py", "motion.py", "vision/segmentation.py"}


def test_the_config_file_is_read_only_at_the_edges():
    found = [
        str(f.relative_to(PACKAGE))
        for f in files(".")
        if "load_config(" in f.read_text()
        and not str(f.relative_to(PACKAGE)).startswith("commands/")
        and f.name != "settings.py"
        and str(f.relative_to(PACKAGE)) not in CONFIG_READERS
    ]
    assert not found, f"load_config() deep in the library: {found}; build settings at the edge and pass them"
