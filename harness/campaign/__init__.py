"""Flight campaigns: the cartesian matrix of `harness fly` flights, each on its own SITL instance, on local
processes or Ray tasks; one row per flight (settings + score columns) in campaign.csv / campaign.json."""

from harness.campaign.campaign import ENGINES, run_campaign
from harness.campaign.flight import fly_spec, plan_once
from harness.campaign.plot import plot_campaign
from harness.campaign.report import summary, write_csv, write_json
from harness.campaign.row import Row
from harness.campaign.spec import FlightSpec, matrix, parse_values

__all__ = ["ENGINES", "FlightSpec", "Row", "fly_spec", "matrix", "parse_values",
           "plan_once", "plot_campaign", "run_campaign", "summary", "write_csv", "write_json"]
