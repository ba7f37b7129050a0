"""Baseline retargeters re-implemented or wrapped for side-by-side benchmarks (`anydexrt bench`)."""
