"""The pinch-heavy study (closure and motion inside pinches, against dex-retargeting): docs/bench-pinch.md.

    python benchmarks/bench_pinch.py [--hands wuji leap] [--quick]

The study lives in `lerobot_anydexrt.bench.pinch_study`; this is its command line.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from lerobot_anydexrt.bench.pinch_study import main  # noqa: E402

if __name__ == "__main__":
    main()
