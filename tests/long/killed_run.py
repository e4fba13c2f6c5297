"""What the long tier's kill-and-resume tests share: JSON lines read as they are now, and a CLI
run sent SIGTERM (a kill the command handles: it ends its launch) once a condition holds."""

import json
import os
import signal
import subprocess
import time
from pathlib import Path


def lines(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(x) for x in path.read_text().splitlines() if x.strip()]


def run_until(cmd: list[str], log_path: Path, condition, limit_s: float) -> bool:
    """Run `cmd` (its output to log_path) and send it SIGTERM as soon as condition() holds,
    polled every second; True when it was killed so, False when it ended or limit_s passed
    first. Its process group is killed outright if it has not ended 90 s after."""
    with open(log_path, "w") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        start, killed = time.time(), False
        try:
            while time.time() - start < limit_s and proc.poll() is None:
                if condition():
                    proc.send_signal(signal.SIGTERM)
                    killed = True
                    break
                time.sleep(1.0)
            proc.wait(timeout=90)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
    return killed
