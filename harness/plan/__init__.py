"""The harness's side of planning (the planning itself is `planner/`, pure): the plan cache (`cache`), the
plan's PNG (`plot`) and its table on the console (`console`)."""
