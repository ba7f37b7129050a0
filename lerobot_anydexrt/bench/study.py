"""One benchmark run end to end: plan, run (resuming from the cache), summarise, write the page."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lerobot_anydexrt.bench import report
from lerobot_anydexrt.bench.cache import ResultCache, TaskKey
from lerobot_anydexrt.bench.runner import Runner, plan
from lerobot_anydexrt.bench.sizes import BenchSize
from lerobot_anydexrt.bench.summary import summarise


@dataclass(frozen=True)
class StudyResult:
    page: Path
    summary: dict[str, Any]
    results: dict[TaskKey, dict[str, Any]]
    planned: int  # tasks of the full plan (more than `results` after a time budget ran out)

    @property
    def failed(self) -> list[dict[str, Any]]:
        return [r for r in self.results.values() if "error" in r]


def run_study(
    size: BenchSize,
    hands: list[str],
    methods: list[str],
    out: Path,
    cache_root: Path,
    command: str,
    real_data: str | Path | None = None,
    progress: bool = True,
    device: str = "cpu",
    jobs: int = 1,
    stop_after_s: float | None = None,
) -> StudyResult:
    """Run every task of `size` for `hands` x `methods` not yet in `cache_root`, then write `out/benchmarks.md`.

    `device`: where the learning methods train ("cuda" on a GPU machine); evaluation and timing stay on the CPU.
    `jobs`: tasks run at once; `stop_after_s`: no task starts after this many seconds, and the page is written
    from the tasks done so far, marked partial (the same command later resumes).
    """
    cache = ResultCache(cache_root)
    runner = Runner(size, cache, real_data, progress=progress, device=device)
    tasks = plan(hands, methods, size, real=real_data is not None)
    info = report.run_info(command, hands, methods, runner.tests, None if real_data is None else str(real_data), device)
    cached = sum(cache.get(t.key) is not None for t in tasks)
    start = time.perf_counter()
    info["jobs"] = jobs
    results = runner.run(tasks, jobs, stop_after_s)
    info |= {
        "wall_seconds": time.perf_counter() - start,
        "tasks": len(tasks),
        "tasks_done": len(results),
        "tasks_run": len(results) - cached,
        "tasks_cached": cached,
        "task_seconds": sum(r.get("wall_seconds", 0.0) for r in results.values()),
        "task_load": [r["load"] for r in results.values() if "load" in r],
    }
    info["load"].append(os.getloadavg()[0])
    summary = summarise(results, hands, methods, size)
    page = report.write(summary, results, info, size, out, {h: runner.hand(h) for h in hands})
    return StudyResult(page, summary, results, len(tasks))
