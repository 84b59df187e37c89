"""`harness preflight`: go/no-go before a real Maja flight, on the mission file that will be uploaded.

Static checks (aircraft, PX4 parameters, mission, energy) and SITL flights in the forecast wind from all
around, each a line with value, threshold and verdict; a report (Markdown, self-contained HTML) and the
`.plan` for QGroundControl. Limits: aircraft/maja/preflight.toml. Reasoning: docs/PREFLIGHT.md.
"""

from harness.preflight.checks import CAUTION, GO, NA, NO_GO, Check, Conditions
from harness.preflight.limits import DEFAULT_LIMITS, Limits, load_limits
from harness.preflight.report import verdict_line, write_report
from harness.preflight.run import PreflightReport, PreflightRequest, run_preflight

__all__ = [
    "CAUTION", "DEFAULT_LIMITS", "GO", "NA", "NO_GO", "Check", "Conditions", "Limits", "PreflightReport",
    "PreflightRequest", "load_limits", "run_preflight", "verdict_line", "write_report",
]
