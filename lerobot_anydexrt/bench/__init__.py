"""`anydexrt bench`: the paper's simulation study (Table 1-3, calibration, stability, coverage, pinch, speed).

Modules, in the order data flows:
- `sizes`: how big a run is (`FULL`, `QUICK`; tests build smaller ones);
- `protocol`: the training operator, the held-out operators, rotations, the real-data split;
- `methods`: the registry (anydexrt, geort, optimization-vector, dexpilot) behind one `Fitted` interface;
- `evaluate`: one fitted method scored on the held-out operators (shared with other benchmark scripts);
- `cache`, `runner`: the task plan, run resumably with a progress bar;
- `summary`, `figures`, `report`: tables, PNGs and `benchmarks.md` / `benchmarks.json` from the results.
"""
