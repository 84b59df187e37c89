"""The embedded autopilot's flight modes, one file each on one base, as PX4's navigator gives each mode a file
on `NavigatorMode`. The navigator (`harness/autopilot/navigator.py`) switches between them through its table
NavMode → mode object and owns what all modes share: the state, the plans, landed detection and guidance."""
