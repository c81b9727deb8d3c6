"""Sampled-data simulation: plants, sensors, input signals and the loop (spec 03 section 5)."""
