"""The autopilot as a process: it does not outlive the process that started it."""

from __future__ import annotations

import os
import subprocess
import sys
import time

from tests.autopilot.sitl import REPO, free_instance

LAUNCHER = """
import subprocess, sys, os
p = subprocess.Popen([sys.executable, "-m", "harness.autopilot", "--instance", sys.argv[1],
                      "--parent-pid", str(os.getpid())],
                     start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
print(p.pid, flush=True)
os._exit(0)
"""


def test_card_an_autopilot_whose_parent_died_without_stopping_it_stops_itself():
    """A flight process killed while it starts its autopilot (the campaign's wall-time guard, SIGTERM landing inside
    Popen) cannot stop it; left running it answered the next flight on that instance's ports and that flight's
    uploads timed out. It notices its parent gone at its next wall-clock heartbeat and exits."""
    launcher = subprocess.run([sys.executable, "-c", LAUNCHER, str(free_instance())], capture_output=True, text=True,
                              cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=60, check=True)
    pid = int(launcher.stdout.split()[0])
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.2)
    os.kill(pid, 9)
    raise AssertionError(f"the orphaned autopilot (pid {pid}) was still running 30 s after its parent died")
