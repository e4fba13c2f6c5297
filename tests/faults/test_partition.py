"""Partitions between the two machines: rt.launch and gpu.launch in two network namespaces
joined by a veth link (tests/faults/netns.py), ROS_IP set per namespace, the master on the rt
side. The link is cut during a dispose and during a grasp, and the gpu side is frozen (SIGSTOP,
then SIGCONT) during a dispose (tests/faults/injector.py, plan "partition").

The motion under way when the fault comes finishes on the rt side (its controller is local);
nothing new is commanded until the gpu side answers again; the loop says it waits, resumes,
records every attempt once, and every fruit is in a cell, in the crate or recorded as dropped."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("rospkg")

sys.path.insert(0, str(Path(__file__).parent))
import netns  # noqa: E402
from harness import MARGIN_S  # noqa: E402
from injector import PARTITIONS, descendants  # noqa: E402

from fruitpack import paths  # noqa: E402
from fruitpack.experiments.episode import read_jsonl  # noqa: E402

LIMIT_S = 1200.0
COUNT = 3
PORT = 11411


def _stop(proc):
    if proc.poll() is None:
        try:
            for pid in [proc.pid] + descendants(proc.pid):  # a frozen node would not shut down
                os.kill(pid, signal.SIGCONT)
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.fixture(scope="module")
def partition(tmp_path_factory):
    if not netns.available():
        pytest.skip("network namespaces need root here")
    out = tmp_path_factory.mktemp("partition")
    attempts = out / "attempts.jsonl"
    ros_home = paths.REPO_ROOT / "build" / "ros_home"
    with netns.two_hosts() as hosts:
        master = f"http://{hosts.rt_ip}:{PORT}"
        base = dict(
            os.environ,
            ROS_MASTER_URI=master,
            ROS_HOME=str(ros_home),
            ROS_LOG_DIR=str(ros_home / "log"),
            PYTHONUNBUFFERED="1",
        )
        rt_env, gpu_env = dict(base, ROS_IP=hosts.rt_ip), dict(base, ROS_IP=hosts.gpu_ip)
        logs = {name: open(out / f"{name}.log", "w") for name in ("rt", "gpu", "injector")}
        rt = hosts.run_in(
            hosts.rt_ns,
            [
                "roslaunch",
                "-p",
                str(PORT),
                "fruitpack_bringup",
                "rt.launch",
                f"count:={COUNT}",
                "seed:=0",
                f"max_placed:={COUNT}",
                f"attempts_path:={attempts}",
                "exit_when_done:=true",
            ],
            env=rt_env,
            stdout=logs["rt"],
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        gpu = hosts.run_in(
            hosts.gpu_ns,
            ["roslaunch", "--wait", "fruitpack_bringup", "gpu.launch"],
            env=gpu_env,
            stdout=logs["gpu"],
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        report = out / "report.json"
        inj = hosts.run_in(
            hosts.rt_ns,
            [sys.executable, str(Path(__file__).with_name("injector.py")), "partition", str(report)],
            env=dict(rt_env, FP_LINK=hosts.rt_link, FP_GPU_PGID=str(gpu.pid)),
            stdout=logs["injector"],
            stderr=subprocess.STDOUT,
        )
        start = time.time()
        try:
            while time.time() - start < LIMIT_S and rt.poll() is None and inj.poll() is None:
                time.sleep(1.0)
        finally:
            for p in (inj,):
                if p.poll() is None:
                    p.terminate()
            _stop(gpu)
            _stop(rt)
            for f in logs.values():
                f.close()
    r = (
        json.loads(report.read_text())
        if report.exists()
        else {"errors": ["no report"], "faults": [], "goals": [], "states": []}
    )
    r["attempts"] = read_jsonl(attempts)
    r["rt_tail"] = (out / "rt.log").read_text()[-3000:]
    return r


@pytest.mark.long_fault
@pytest.mark.parametrize("name", [f"{kind} during {state} {n}" for state, n, _, kind, _ in PARTITIONS])
def test_partition_the_loop_waits_with_a_status_commands_nothing_and_resumes(partition, name):
    found = [f for f in partition["faults"] if f["fault"] == name]
    assert found, (partition["errors"], partition["rt_tail"])
    fault = found[0]
    assert fault["end"] is not None
    goals = [g for g in partition["goals"] if fault["start"] + MARGIN_S < g[0] < fault["end"]]
    assert not goals, f"commanded during {name}: {goals}"
    waits = [line for t, line in partition["states"] if fault["start"] <= t <= fault["end"] + 1 and "waiting:" in line]
    assert waits, [line for t, line in partition["states"] if fault["start"] - 5 <= t <= fault["end"] + 5]
    after = [line for t, line in partition["states"] if t > fault["end"] and "resumed after" in line]
    assert after, "the loop did not resume"


@pytest.mark.long_fault
def test_partition_every_attempt_recorded_once_and_every_fruit_accounted_for(partition):
    assert not partition["errors"], partition["errors"]
    summary = partition["summary"]
    assert summary is not None, partition["rt_tail"]
    attempts = partition["attempts"]
    assert [a["index"] for a in attempts] == list(range(len(attempts)))
    assert summary["trials"] == sum(a.get("closed", True) for a in attempts)
    where = [f["location"] for f in partition.get("fruit", [])]
    assert len(where) == COUNT, where
    outside = sum(w in ("table", "floor", "other") for w in where)
    assert sum(w in ("tray", "crate") for w in where) + outside == COUNT, where
    assert outside <= sum(a["dropped"] for a in attempts), (where, attempts)
    # each attempt says what it waited for: the three partitions fell into attempts 0 and 1
    waited = [a["dependency_waits"] for a in attempts if a["dependency_wait_s"] > 0]
    assert len(waited) >= 2, [(a["index"], a["dependency_waits"]) for a in attempts]
