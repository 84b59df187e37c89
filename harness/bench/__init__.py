"""The measurements behind docs/BENCHMARKS.md (`harness bench TARGET`), each a Markdown table.

Speed is measured here, never asserted in tests. Timings are medians over repeats (the machine is shared and
noisy); quote ratios and medians."""
