"""One flight: the orchestrator (`orchestrator.Flight`: plan → mission → SITL flight → MCAP → score), one SITL
instance (`sitl`: simulator thread + autopilot process), the ground station (`gcs`, MAVSDK), and the faults
injected into a flight (`faults`, the `--fault` grammar; `linkproxy`, the ground-station link's proxy).

Nothing is imported here: `harness sitl` needs `sitl` without MAVSDK, and campaigns' worker processes import
`orchestrator` on their own."""
