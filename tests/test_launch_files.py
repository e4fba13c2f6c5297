"""fruitpack_bringup's launch files as roslaunch reads them: two_machines.launch puts every
node on the machine SPEC's ROS graph names, with the hosts, user and env-loader given, and
sim.launch starts the union of rt.launch and gpu.launch."""

import os

import pytest

roslaunch_config = pytest.importorskip("roslaunch.config")
rospkg = pytest.importorskip("rospkg")

RT = {
    "/fruitpack_sim",
    "/robot_state_publisher",
    "/hand_eye_publisher",
    "/planner",
    "/controller",
    "/cloud_registration",
    "/cloud_fusion",
    "/collision_scoring",
    "/picking_loop",
    "/diagnostics_aggregator",
    "/workcell_markers",
}
GPU = {"/segmentation", "/grid_detector", "/grasp_detector", "/next_best_view", "/grading"}


def _load(name, *args):
    path = os.path.join(rospkg.RosPack().get_path("fruitpack_bringup"), "launch", name)
    return roslaunch_config.load_config_default([(path, list(args))] if args else [path], None, verbose=False)


def _nodes(cfg):
    return {n.namespace + n.name: n for n in cfg.nodes}


def test_two_machines_puts_each_node_on_its_spec_machine():
    cfg = _load(
        "two_machines.launch",
        "rt_host:=127.0.0.1",
        "gpu_host:=localhost",
        "user:=lab",
        "env_loader:=/opt/fruitpack/env_loader.sh",
    )
    nodes = _nodes(cfg)
    assert set(nodes) == RT | GPU
    for name, node in nodes.items():
        machine = cfg.machines[node.machine_name]
        assert node.machine_name == ("rt" if name in RT else "gpu"), name
        assert machine.address == ("127.0.0.1" if name in RT else "localhost"), name
        assert machine.user == "lab" and machine.env_loader == "/opt/fruitpack/env_loader.sh"


def test_sim_launch_is_the_two_halves_on_one_machine():
    assert set(_nodes(_load("sim.launch"))) == set(_nodes(_load("rt.launch"))) | set(_nodes(_load("gpu.launch")))
    assert set(_nodes(_load("rt.launch"))) == RT and set(_nodes(_load("gpu.launch"))) == GPU
    assert "/rviz" in _nodes(_load("sim.launch", "gui:=true"))
    cfg = _load("sim.launch")
    assert cfg.params["/fruitpack/perception/initial_view"].value == "top"
    assert cfg.params["/fruitpack/loop/views"].value == ["crate_near", "crate_far"]
    assert cfg.params["/use_sim_time"].value is True


def test_roslaunch_lists_the_nodes_of_two_machines_with_both_hosts_local():
    import subprocess

    out = subprocess.run(
        [
            "roslaunch",
            "--nodes",
            "fruitpack_bringup",
            "two_machines.launch",
            "rt_host:=localhost",
            "gpu_host:=127.0.0.1",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    assert set(out.stdout.split()) == RT | GPU
    check = subprocess.run(
        ["roslaunch", "--files", "fruitpack_bringup", "two_machines.launch"], capture_output=True, text=True, timeout=60
    )
    assert check.returncode == 0 and "rt.launch" in check.stdout and "gpu.launch" in check.stdout, check.stderr


def test_rviz_opens_a_config_inside_its_package():
    """gui:=true resolves rviz's -d argument through $(find) to a file in the package itself,
    so the same launch works from an install space (no path up out of the package)."""
    for pkg, launch, args in (
        ("fruitpack_bringup", "sim.launch", ["gui:=true"]),
        ("fruitpack_perception", "perception.launch", ["gui:=true"]),
    ):
        path = os.path.join(rospkg.RosPack().get_path(pkg), "launch", launch)
        cfg = roslaunch_config.load_config_default([(path, args)], None, verbose=False)
        (rviz,) = [n for n in cfg.nodes if n.package == "rviz"]
        config = rviz.args.split("-d", 1)[1].split()[0]
        root = rospkg.RosPack().get_path(pkg)
        assert ".." not in config and os.path.realpath(config).startswith(os.path.realpath(root)), config
        assert os.path.isfile(config), config
