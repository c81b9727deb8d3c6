"""Sampled-data simulation: plants, sensors, input signals and the loop (Appendix I)."""
