"""The thesis's experiments, rerunnable: chapter 5's study on two square regions is `chapter5`; `study` runs one
kind of it as `harness experiment` does and writes its report."""
