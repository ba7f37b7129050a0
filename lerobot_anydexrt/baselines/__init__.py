"""Baseline retargeters re-implemented or wrapped for side-by-side benchmarks (`notes/evaluation.md`)."""
