"""The embedded PX4-compatible autopilot: simulator MAVLink protocol in, PX4-like GCS link out.

It meets the simulator only on the wire (TCP 4560 + instance) and imports nothing from harness.sim.
Run it with `python -m harness.autopilot --instance N --params PATH`.
"""
