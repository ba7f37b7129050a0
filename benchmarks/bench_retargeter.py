"""Entry point of the retargeter study (`lerobot_anydexrt.bench.retargeter_study`): docs/retargeter.md and its JSON.

python benchmarks/bench_retargeter.py [--quick] [--hands wuji inspire] [--out docs]
"""

from lerobot_anydexrt.bench.retargeter_study import main

if __name__ == "__main__":
    raise SystemExit(main())
