"""Benchmarks: they print figures (median of repeats, ratios against a reference), never gate."""
