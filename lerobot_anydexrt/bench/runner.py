"""Plan and run the benchmark's tasks, each cached, with one progress bar over all of them.

Tasks (one fit and one evaluation each, keyed by hand / method / variant / seed):
- Table 1, stability, coverage, pinch, Table 2: every hand x method, every seed of the stochastic
  methods (one run of the deterministic ones), on the held-out operators;
- Table 3: AnyDexRT on Wuji with loss terms switched off (its "+ anchors" row is the Table 1 run) and
  with GeoRT-style two-way Chamfer;
- calibration sensitivity: every method on Wuji, training and test data rotated about each axis of the
  size (seed 0);
- real-data check: every method trained on the first 80 % of a real recording and scored on the rest.

They are planned in that order (rotations about x and z, an extension of the paper's sweep about y,
last), so a run stopped early has the main tables first.

A task whose result is in the cache is not run again; a method that cannot handle a hand reports its
error message instead of stopping the run (and is not cached, so the next run tries it again). With
`jobs` > 1 the tasks run in that many worker processes, each with its share of the CPU threads (tasks
are independent and seeded; the parent alone writes the cache).
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import time
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from lerobot_anydexrt.bench import protocol
from lerobot_anydexrt.bench.cache import ResultCache, TaskKey
from lerobot_anydexrt.bench.evaluate import evaluate
from lerobot_anydexrt.bench.methods import FitContext, method
from lerobot_anydexrt.bench.sizes import BenchSize
from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.hands import load_hand
from lerobot_anydexrt.settings import hand_asset_dir, set_hand_asset_dir

DEFAULT = "default"
REAL = "real"
ABLATION_HAND = "wuji"
CALIBRATION_HAND = "wuji"
PAPER_ROTATION_AXIS = "y"
# Table 3 (paper: P-Chamfer 4.1, + distance 83.8, + motion 89.1, + anchors 92.3); "+ anchors" is DEFAULT.
ABLATION: dict[str, dict[str, Any]] = {
    "ablate-p-chamfer": {"ablate": ("distance", "motion", "anchor")},
    "ablate-distance": {"ablate": ("motion", "anchor")},
    "ablate-motion": {"ablate": ("anchor",)},
    "full-chamfer": {"full_chamfer": True},
}


def rotation_variant(axis: str, degrees: float) -> str:
    return f"rot-{axis}{degrees:+.0f}"


@dataclass(frozen=True)
class Task:
    key: TaskKey
    full: bool = True  # every metric (False: motion consistency only)
    clouds: bool = False
    options: dict[str, Any] = field(default_factory=dict)  # TrainConfig switches of the ablation
    rotation: tuple[str, float] | None = None


def plan(hands: Iterable[str], methods: Iterable[str], size: BenchSize, real: bool) -> list[Task]:
    """Every task of a run, Table 1 first (so a partial run already fills the main table).

    Table 1 goes seed by seed over the hands: tasks run side by side are then of different hands, so two
    workers never fit the same hand's GeoRT neural FK at once (seed 0 fits it, later seeds load it)."""
    hands, methods = list(hands), [method(m) for m in methods]
    tasks = [
        Task(TaskKey(h, m.name, DEFAULT, s), clouds=(s == 0 and m.name == "anydexrt"))
        for s in range(size.seeds)
        for h in hands
        for m in methods
        if s == 0 or m.stochastic
    ]
    if ABLATION_HAND in hands and "anydexrt" in [m.name for m in methods] and size.ablation_seeds:
        tasks += [
            Task(TaskKey(ABLATION_HAND, "anydexrt", v, s), options=o)
            for v, o in ABLATION.items()
            for s in range(size.ablation_seeds)
        ]
    rotations = (
        [
            Task(TaskKey(CALIBRATION_HAND, m.name, rotation_variant(a, d), 0), full=False, rotation=(a, d))
            for a in size.rotation_axes
            for d in size.rotations
            for m in methods
        ]
        if CALIBRATION_HAND in hands
        else []
    )
    # The paper's sweep (about y) before the real-data check, the x and z extension last.
    tasks += [t for t in rotations if t.rotation[0] == PAPER_ROTATION_AXIS]
    if real:
        real_hands = hands if size.real_hands is None else [h for h in hands if h in size.real_hands]
        tasks += [Task(TaskKey(h, m.name, REAL, 0)) for h in real_hands for m in methods]
    tasks += [t for t in rotations if t.rotation[0] != PAPER_ROTATION_AXIS]
    return tasks


class Runner:
    """Runs planned tasks against a cache; holds the study's data (built on first use) and loaded hands."""

    def __init__(
        self,
        size: BenchSize,
        cache: ResultCache,
        real_path: str | Path | None = None,
        progress: bool = True,
        device: str = "cpu",
    ) -> None:
        self.size, self.cache, self.real_path, self.progress = size, cache, real_path, progress
        self.context = FitContext(device=device)
        self._hands: dict[str, Any] = {}

    @cached_property
    def training(self) -> protocol.TrainingSet:
        return protocol.training_set(self.size.train_frames, self.size.contact_poses)

    @cached_property
    def tests(self) -> list[protocol.TestSet]:
        return protocol.size_matched(
            protocol.held_out_sets(self.size.held_out, self.size.eval_frames, self.size.pinch_frames), self.training
        )

    @cached_property
    def real(self) -> tuple[protocol.TrainingSet, protocol.TestSet]:
        if self.real_path is None:
            raise AnyDexRTError("The real-data check needs a recording; pass one with --real-data FILE.")
        return protocol.real_data(self.real_path)

    def hand(self, name: str) -> Any:
        if name not in self._hands:
            self._hands[name] = load_hand(name)
        return self._hands[name]

    def data(self, task: Task) -> tuple[protocol.TrainingSet, list[protocol.TestSet]]:
        if task.key.variant == REAL:
            train, test = self.real
            return train, [test]
        if task.rotation is None:
            return self.training, self.tests
        rotation = protocol.misalignment(*task.rotation)
        return self.training.rotated(rotation), [t.rotated(rotation) for t in self.tests]

    def run_task(self, task: Task) -> dict[str, Any]:
        start = time.perf_counter()
        hand = self.hand(task.key.hand)
        train, tests = self.data(task)
        try:
            fitted = method(task.key.method).fit(hand, train, task.key.seed, self.size, self.context, **task.options)
            scores = evaluate(fitted, hand, tests, self.size, full=task.full, clouds=task.clouds)
        except AnyDexRTError as exc:
            return {"key": asdict(task.key), "error": str(exc)}
        seconds = time.perf_counter() - start
        return {
            "key": asdict(task.key),
            "fit": fitted.info,
            "wall_seconds": seconds,
            "load": os.getloadavg()[0],
            **scores,
        }

    def run(self, tasks: list[Task], jobs: int = 1, stop_after_s: float | None = None) -> dict[TaskKey, dict[str, Any]]:
        """Results of the `tasks` that are cached or run now (in plan order, `jobs` at a time, with a progress
        bar). Each result is cached as soon as it arrives, so an interrupted run loses only the tasks in
        flight; after `stop_after_s` seconds no new task starts, and the tasks not started are left out of
        the returned results (a later run does them)."""
        results = {t.key: self.cache.get(t.key) for t in tasks}
        todo = [t for t in tasks if results[t.key] is None]
        deadline = None if stop_after_s is None else time.monotonic() + stop_after_s
        bar = tqdm(total=len(todo), desc="anydexrt bench", unit="task", disable=not self.progress)
        for task, result in self._results(todo, jobs, deadline):
            k = task.key
            bar.set_postfix_str(f"{k.hand} {k.method} {k.variant} seed {k.seed}")
            bar.update()
            results[k] = result
            if "error" not in result:  # a failure is retried by the next run
                self.cache.put(k, result)
        bar.close()
        return {k: r for k, r in results.items() if r is not None}

    def _results(self, todo: list[Task], jobs: int, deadline: float | None) -> Iterator[tuple[Task, dict[str, Any]]]:
        in_time = lambda: deadline is None or time.monotonic() < deadline  # noqa: E731
        if jobs <= 1 or len(todo) <= 1:
            for task in todo:
                if not in_time():
                    return
                yield task, self.run_task(task)
            return

        threads = max(1, (os.cpu_count() or 1) // jobs)
        setup = (self.size, self.real_path, self.context.device, threads, hand_asset_dir())
        pending = iter(todo)
        # spawn, not fork: torch's thread pools do not survive a fork. At most `jobs` tasks are in flight, so
        # tasks start in plan order and the deadline is checked before each.
        with ProcessPoolExecutor(
            jobs, mp_context=multiprocessing.get_context("spawn"), initializer=_start_worker, initargs=setup
        ) as pool:
            running = {pool.submit(_run_in_worker, t): t for t in itertools.islice(pending, jobs if in_time() else 0)}
            while running:
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in done:
                    task = running.pop(future)
                    if in_time():
                        for nxt in itertools.islice(pending, 1):
                            running[pool.submit(_run_in_worker, nxt)] = nxt
                    yield task, future.result()


_worker: Runner | None = None


def _start_worker(
    size: BenchSize, real_path: str | Path | None, device: str, threads: int, hand_dir: Path | None
) -> None:
    """A worker process's own runner (its data and hands are built once per worker)."""
    import torch

    global _worker
    torch.set_num_threads(threads)
    set_hand_asset_dir(hand_dir)
    _worker = Runner(size, ResultCache(os.devnull), real_path, progress=False, device=device)


def _run_in_worker(task: Task) -> dict[str, Any]:
    assert _worker is not None, "the worker was not started"
    return _worker.run_task(task)
