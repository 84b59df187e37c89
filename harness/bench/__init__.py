"""The measurements behind docs/BENCHMARKS.md (`harness bench TARGET`), each a Markdown table.

Speed is measured here, never asserted in tests. Timings are medians over repeats (the machine is shared and
noisy); quote ratios and medians."""

from __future__ import annotations

import os
import platform


def machine() -> str:
    """The first line of every table: what it was measured on."""
    return f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
