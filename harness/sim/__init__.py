"""The simulator side of SITL: JSBSim Maja + wind + geofence behind PX4's simulator TCP protocol.

Start instance N in-process::

    from harness.sim.server import SimConfig, Simulator
    sim = Simulator(SimConfig(instance=N, exchange_rate_hz=250, speed_factor=None))
    sim.start()          # listening on 127.0.0.1:4560+N; the autopilot connects as a client
    ...
    sim.stop()

or as its own process: ``python -m harness.sim --instance N --rate 250 --speed-factor max``.
The PX4 actuator index map is `harness.sim.actuators.ACTUATOR_MAP` (table in
aircraft/maja/README.md). Nothing here imports `harness.autopilot`: the two meet on the wire only.
"""
