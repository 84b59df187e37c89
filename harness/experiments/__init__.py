"""The thesis's experiments, rerunnable: chapter 5's study on two square regions is `chapter5`."""
