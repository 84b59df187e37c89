"""The simulator as its own process (how the orchestrator runs it): start, serve, stop by PID."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

from raw_autopilot import RawAutopilot


def test_simulator_process_serves_instance_port_and_exits_cleanly_on_sigterm(instance):
    proc = subprocess.Popen([sys.executable, "-m", "harness.sim", "--instance", str(instance), "--rate", "50",
                             "--wind", "5", "--wind-dir", "270", "--turbulence", "light", "--seed", "3"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ap = None
    try:
        ap = RawAutopilot(4560 + instance, connect_timeout_s=20.0)
        msgs = ap.fly_steps(50)
        times = [m.time_usec for m in msgs if m.get_type() == "HIL_SENSOR"]
        assert times[-1] - times[0] == 49 * 20_000
        ap.close()
        ap = None
        time.sleep(0.2)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=10)
        assert f"listening on tcp://127.0.0.1:{4560 + instance}" in out
        assert "lockstep" in out and "disconnected" in out
        assert "Traceback" not in err
    finally:
        if ap is not None:
            ap.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)


def test_simulator_process_rejects_a_bad_exchange_rate():
    res = subprocess.run([sys.executable, "-m", "harness.sim", "--instance", "999", "--rate", "60"],
                         capture_output=True, text=True, timeout=30)
    assert res.returncode == 2
    assert "exchange rate must divide the 250 Hz JSBSim rate" in res.stderr
