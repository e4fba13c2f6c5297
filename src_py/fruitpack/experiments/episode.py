"""One picking episode in the simulation through the whole ROS pipeline (`sim.launch`), run
as a roslaunch subprocess on its own master, and its summary: the SPEC metrics from the loop's
attempts.jsonl and the episode recorder's truth.jsonl. `fruitpack demo` is one episode; the
experiments run many."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from fruitpack import paths
from fruitpack.loop.metrics import damage_counts, summarise, unattempted, with_damage, with_truth
from fruitpack.sim.realism import provenance

EPISODE_FILES = (
    "attempts.jsonl",
    "truth.jsonl",
    "first_view_masks.png",
    "tray_end.png",
    "summary.json",
    "roslaunch.log",
    "grasp_candidates.png",
    "roslaunch.pid",
)


def read_jsonl(path: Path) -> list[dict]:
    if not path.exists():
        return []
    out = []
    for line in path.read_text().splitlines():
        if line.strip():
            try:
                out.append(json.loads(line))
            except ValueError:
                pass  # a line cut short by a kill: the attempt is lost, not the file
    return out


def summarise_episode(
    attempts: Sequence[dict],
    truth: Sequence[dict],
    fruit: str,
    count: int,
    seed: int,
    wall_s: float,
    after_last: dict | None = None,
) -> dict:
    """SPEC's metrics of one scene. Where the recorder's truth exists, `clearance` is the fruit
    the sim finds in tray cells over the fruit present, and the damage figures are its largest
    grip forces and impacts (fruitpack.sim.damage)."""
    after_last = unattempted([after_last or {}])
    m = summarise(attempts, count, after_last)
    m.update(
        fruit=fruit, count=count, scenes=[{"fruit": fruit, "count": count, "seed": seed}], wall_s=wall_s, **after_last
    )
    final = truth[-1]["fruit"] if truth else []
    if final:
        in_cells = [f for f in final if f["location"] == "tray"]
        with_truth(m, len(in_cells), attempts)
        m["left_in_crate"] = sum(f["location"] == "crate" for f in final)
        m["dropped_outside"] = sum(f["location"] in ("table", "floor", "other") for f in final)
        with_damage(m, damage_counts(final))
        cells = [tuple(f["cell"]) for f in in_cells]
        m["cells_shared"] = len(cells) - len(set(cells))
        m["in_reject_bin"] = sum(f["location"] == "reject" for f in final)
        from fruitpack.experiments.accounting import grading_figures, grading_marks

        graded = grading_marks(final)
        if graded:  # a graded kind: how the loop sorted it, by the sim's truth (SPEC's shift keys)
            from fruitpack.grading import load_standard

            places = {f["id"]: f["location"] for f in final}
            m["sorting"] = grading_figures(places, graded, load_standard(fruit).reject)
    return m


def metrics_table(m: dict) -> str:
    rows = [
        ("trials (gripper closed)", m["trials"]),
        ("placed (loop)", m["placed"]),
        ("placed in cells (sim truth)", m.get("placed_in_cells", "-")),
        ("dropped", m["dropped"]),
        ("success rate", f"{m['success_rate']:.1%}"),
        ("clearance", f"{m['clearance']:.1%}"),
        ("grasp feasibility", f"{m['grasp_feasibility']:.1%}"),
        ("grasp plans accepted", f"{m['grasp_plan_acceptance']:.1%}"),
        ("views per grasp", f"{m['views_per_grasp']:.2f}"),
        ("cycle time (sim s / placed)", "-" if m["cycle_time_s"] is None else f"{m['cycle_time_s']:.1f}"),
        ("wall s / attempt", "-" if m["wall_per_attempt_s"] is None else f"{m['wall_per_attempt_s']:.1f}"),
        (
            "perception latency (ms)",
            "-" if m.get("perception_latency_ms") is None else f"{m['perception_latency_ms']:.0f}",
        ),
        (
            "placed per minute (robot clock)",
            "-" if m.get("placed_per_minute") is None else f"{m['placed_per_minute']:.2f}",
        ),
        ("idle share", "-" if m.get("idle_share") is None else f"{m['idle_share']:.1%}"),
        ("frame to grasp (ms, median)", "-" if m.get("frame_to_grasp_ms") is None else f"{m['frame_to_grasp_ms']:.0f}"),
        ("max grip force on a fruit (N)", "-" if "max_grip_force_n" not in m else f"{m['max_grip_force_n']:.1f}"),
        ("impacts per fruit out of the crate", "-" if "impacts" not in m else f"{m['impacts']:.2f}"),
        ("bruise events", m.get("bruise_events", "-")),
        ("bruised share of the placed", "-" if "bruise_share" not in m else f"{m['bruise_share']:.1%}"),
        ("wall time (s)", f"{m['wall_s']:.0f}"),
    ]
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"{name:<{width}}  {value}" for name, value in rows)


def attempt_line(a: dict) -> str:
    what = "placed" if a["placed"] else ("dropped" if a["dropped"] else a["reason"])
    return (
        f"attempt {a['index']:>2}: {what} (view {a['view']}, target {a['target']}, score {a['grasp_score']:.2f}, "
        f"{a['candidates_tried']} plan(s), width {a['grip_width'] * 1000:.0f} mm, {a['sim_time_s']:.1f} s sim, "
        f"{a['wall_s']:.1f} s wall)"
    )


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop_launch(proc: subprocess.Popen, grace_s: float = 30.0):
    """SIGINT to the launch's process group (roslaunch shuts its nodes down), SIGKILL after
    grace_s or when a second Ctrl-C / kill cuts the wait short: no node outlives the episode."""

    def kill():
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()

    if proc.poll() is not None:
        return
    os.killpg(proc.pid, signal.SIGINT)
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        kill()
    except BaseException:  # a second Ctrl-C or kill while waiting
        kill()
        raise


def unfinished_reason(log: Path) -> str:
    """Why an episode's launch ended before its loop did: the nodes roslaunch saw die (a
    required one ends the launch), from its log."""
    text = log.read_text(errors="replace") if log.exists() else ""
    died = []
    for m in re.finditer(r"\[([^\]\s]+)-\d+\] process has died \[pid \d+, exit code (-?\d+)", text):
        name = f"{m.group(1)} (exit code {m.group(2)})"
        if name not in died:
            died.append(name)
    why = "the launch ended before the loop did"
    return f"{why}: {', '.join(died)} died (see {log})" if died else f"{why} (see {log})"


def run_episode(
    fruit: str,
    count: int,
    seed: int,
    out: Path,
    gui: bool = False,
    timeout_s: float = 3600.0,
    resume: bool = False,
    on_attempt: Callable[[dict], None] | None = None,
    layout: str = "random",
    extra_args: Sequence[str] = (),
    stop=None,
    port: int | None = None,
    realism: str = "nominal",
    max_placed: int | None = None,
) -> dict:
    """Run sim.launch on (fruit, count, seed) in the realism profile until the loop ends (or timeout_s of wall time),
    printing nothing itself; `on_attempt` gets each attempts.jsonl line as it is appended;
    `stop` (a threading.Event) set ends the launch early; `port`: the master's (default: a free
    one). Returns the summary, also written to out/summary.json."""
    stamp = provenance(realism)
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    if not resume:
        for name in EPISODE_FILES:
            (out / name).unlink(missing_ok=True)
        shutil.rmtree(out / "grasps", ignore_errors=True)
    if shutil.which("roslaunch") is None:
        raise RuntimeError("roslaunch is not on PATH: run `source ./env.sh` (or `make demo`)")
    port = port or _free_port()
    ros_home = paths.REPO_ROOT / "build" / "ros_home"
    env = dict(
        os.environ,
        ROS_MASTER_URI=f"http://127.0.0.1:{port}",
        ROS_HOME=str(ros_home),
        ROS_LOG_DIR=str(ros_home / "log"),
        PYTHONUNBUFFERED="1",
    )
    cmd = [
        "roslaunch",
        "-p",
        str(port),
        "fruitpack_bringup",
        "sim.launch",
        f"fruit:={fruit}",
        f"count:={count}",
        f"seed:={seed}",
        f"layout:={layout}",
        f"realism:={realism}",
        f"max_placed:={count if max_placed is None else max_placed}",
        f"gui:={str(gui).lower()}",
        f"record_dir:={out}",
        f"attempts_path:={out / 'attempts.jsonl'}",
        "show_grasp:=true",
        "max_previews:=1",
        f"preview_dir:={out / 'grasps'}",
        *extra_args,
    ]
    attempts_path = out / "attempts.jsonl"
    seen = len(read_jsonl(attempts_path))
    t0 = time.time()
    with open(out / "roslaunch.log", "a") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        (out / "roslaunch.pid").write_text(f"{proc.pid}\n")  # its process group, should this process die hard
        try:
            while proc.poll() is None:
                if time.time() - t0 > timeout_s:
                    print(f"episode: {timeout_s:.0f} s of wall time used up; stopping the launch", file=sys.stderr)
                    break
                if stop is not None and stop.is_set():
                    break
                lines = read_jsonl(attempts_path)
                for a in lines[seen:]:
                    if on_attempt:
                        on_attempt(a)
                seen = max(seen, len(lines))
                time.sleep(0.5)
        finally:
            _stop_launch(proc)
            (out / "roslaunch.pid").unlink(missing_ok=True)
    wall = time.time() - t0
    lines = read_jsonl(attempts_path)
    for a in lines[seen:]:
        if on_attempt:
            on_attempt(a)
    truth = read_jsonl(out / "truth.jsonl")
    end = [t for t in truth if t.get("event") == "end"]
    last = end[-1]["summary"] if end else {}
    summary = summarise_episode(lines, truth, fruit, count, seed, wall, last)
    summary["scenes"][0]["layout"] = layout
    summary.update(stamp)
    summary["finished"] = bool(end)
    summary["stop_reason"] = end[-1]["summary"].get("stop_reason") if end else unfinished_reason(out / "roslaunch.log")
    previews = sorted((out / "grasps").glob("*.png"))
    if previews:
        shutil.copyfile(previews[0], out / "grasp_candidates.png")
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary
