"""Every ROS name the nodes use is relative or private, so a launch can push a whole cell into
a namespace (`ns:=`; tests/test_two_launches.py runs one): no string literal in a node
script, a C++ node or fruitpack_ros starts with "/" but the global names, no launch file
remaps or passes an absolute name, and the rviz configs (started inside the cell's namespace)
subscribe to relative topics."""

import re

from fruitpack import paths

SRC = paths.REPO_ROOT / "catkin_ws" / "src"
# Names every cell shares, or that are not ROS names. The diagnostics topics are global by ROS's
# convention, as /rosout is: diagnostic_updater publishes /diagnostics, rosdiagnostic reads
# /diagnostics_agg; each cell's statuses stay apart by their node names (with the namespace).
GLOBAL = ("/clock", "/use_sim_time", "/tf", "/tf_static", "/sys/", "/fruitpack_cli", "/fruitpack_probe", "/diagnostics")
LITERAL = re.compile(r"""(["'])(/[A-Za-z][^"']*)\1""")


def node_sources():
    files = [p for p in SRC.glob("*/scripts/*") if p.is_file()]
    files += list(SRC.glob("*/src/*.cpp")) + list(SRC.glob("*/src/*.hpp"))
    files += list((SRC / "fruitpack_ros" / "src" / "fruitpack_ros").glob("*.py"))
    return files


def absolute_literals(text):
    out = []
    for line in text.splitlines():
        code = line.split("//")[0] if "//" in line and not line.strip().startswith("#") else line
        if code.strip().startswith(("#", "//", "*")):
            continue
        for m in LITERAL.finditer(code):
            name = m.group(2)
            suffix = code[: m.start()].rstrip().endswith("+")  # a key under a namespace given as a variable
            if not suffix and not name.startswith(GLOBAL) and " " not in name:  # a sentence is a message
                out.append(name)
    return out


def test_node_code_uses_no_absolute_names():
    found = {str(p.relative_to(SRC)): absolute_literals(p.read_text()) for p in node_sources()}
    assert len(found) >= 15
    assert {f: names for f, names in found.items() if names} == {}


def test_the_check_finds_an_absolute_name():
    assert absolute_literals('rospy.Subscriber("/camera/color/image_raw", Image, cb)') == ["/camera/color/image_raw"]
    assert absolute_literals('nh.getParam(ns + "/tray/yaw", v);') == []  # a key suffix, not a name
    assert absolute_literals('rospy.Publisher("/clock", Clock)') == []


def test_launch_files_remap_and_pass_relative_names():
    absolute = re.compile(r'<remap [^>]*(from|to)="/|name="joint_states"[^>]*value="/|default="/[a-z]')
    bad = {}
    for launch in list(SRC.glob("*/launch/*.launch")) + list(SRC.glob("*/test/*.test")):
        hits = [line.strip() for line in launch.read_text().splitlines() if absolute.search(line)]
        hits = [h for h in hits if 'name="ns" default="/"' not in h]
        if hits:
            bad[launch.name] = hits
    assert bad == {}


def test_rviz_configs_subscribe_to_relative_topics():
    configs = list(SRC.glob("*/rviz/*.rviz"))
    assert len(configs) >= 2
    absolute = {
        c.name: [line.strip() for line in c.read_text().splitlines() if re.search(r"Topic: /", line)] for c in configs
    }
    assert {name: lines for name, lines in absolute.items() if lines} == {}
