"""Multi-region Dubins coverage planner (thesis ch. 3-4): pure functions over typed dataclasses."""
