"""`anydexrt bench`: the task plan, the cache, the summary arithmetic, and one tiny end-to-end run.

The end-to-end run is `--quick`'s code path at an even smaller size (one hand, a few frames and steps,
two seeds so seed statistics exist) and checks what the page and the JSON promise, and that a second run
resumes entirely from the cache.
"""

from __future__ import annotations

import json
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from lerobot_anydexrt.bench import report
from lerobot_anydexrt.bench.cache import ResultCache, TaskKey
from lerobot_anydexrt.bench.runner import ABLATION, plan
from lerobot_anydexrt.bench.sizes import FULL, QUICK
from lerobot_anydexrt.bench.summary import stability_mm
from lerobot_anydexrt.cli import main

METHODS = ["anydexrt", "geort", "optimization-vector", "dexpilot"]
TINY = replace(
    QUICK,
    name="tiny",
    seeds=2,
    train_frames=400,
    contact_poses=200,
    held_out=1,
    eval_frames=6,
    n_dirs=1,
    pinch_frames=10,
    latency_frames=10,
    anydexrt_steps=4,
    geort_steps=3,
    geort_batch=64,
    geort_fk_epochs=1,
    geort_fk_samples=20_000,
    rotations=(90.0,),
    ablation_seeds=0,
    stability_frames=6,
    cloud_frames=10,
)


def test_plan_covers_every_table_and_puts_table1_first():
    tasks = plan(["wuji", "allegro"], METHODS, QUICK, real=True)
    keys = [t.key for t in tasks]
    table1 = [k for k in keys if k.variant == "default"]
    # stochastic methods get every seed, deterministic ones one run
    assert len(table1) == 2 * (2 * QUICK.seeds + 2)
    assert keys[: len(table1)] == table1
    # a hand's GeoRT seeds are far apart in the plan, so workers side by side do not fit its neural FK twice
    geort = [i for i, k in enumerate(keys) if k.method == "geort" and k.hand == "wuji"]
    assert min(b - a for a, b in zip(geort, geort[1:])) > 2
    assert {k.variant for k in keys if k.variant.startswith("ablate") or k.variant == "full-chamfer"} == set(ABLATION)
    rotations = [k for k in keys if k.variant.startswith("rot-")]
    assert len(rotations) == len(QUICK.rotations) * len(QUICK.rotation_axes) * len(METHODS)
    assert all(k.hand == "wuji" and k.seed == 0 for k in rotations)
    assert {k.hand for k in keys if k.variant == "real"} == set(QUICK.real_hands)
    # Wuji extras need Wuji; without it only Table 1 is planned
    assert {t.key.variant for t in plan(["allegro"], METHODS, QUICK, real=False)} == {"default"}


def test_sizes_have_distinct_fingerprints_but_seed_count_does_not_matter():
    assert FULL.fingerprint() != QUICK.fingerprint()
    assert QUICK.with_seeds(7).fingerprint() == QUICK.fingerprint()


def test_cache_round_trip_and_missing(tmp_path):
    cache = ResultCache(tmp_path)
    key = TaskKey("wuji", "geort", "default", 3)
    assert cache.get(key) is None
    cache.put(key, {"lmc": 1.5})
    assert cache.get(key) == {"lmc": 1.5}
    cache.path(key).write_text("{truncated")
    assert cache.get(key) is None


def test_stability_is_the_seed_spread_of_positions():
    base = np.zeros((4, 5, 3))
    shifted = base.copy()
    shifted[..., 0] += 0.002  # every tip 2 mm apart along x between the two seeds
    assert stability_mm([{"positions": base.tolist()}, {"positions": shifted.tolist()}]) == pytest.approx(
        2 / np.sqrt(2)
    )
    assert stability_mm([{"positions": base.tolist()}]) is None  # one seed has no spread


def test_ordering_states_where_a_claim_fails_and_checks_the_real_recording_too():
    from lerobot_anydexrt.bench.summary import ordering

    def cell(lmc, mapper=None, spread=1.0):
        return {"lmc": {"mean": lmc}, "mapper_lmc": {"mean": mapper}, "stability_mm": spread}

    methods = ["anydexrt", "geort", "optimization-vector"]

    def row(ours, geort, opt):
        return {"anydexrt": cell(ours, 90.0, 1.0), "geort": cell(geort, geort, 5.0), "optimization-vector": cell(opt)}

    summary = {
        "table1": {"wuji": row(80.0, 60.0, 70.0), "leap": row(70.0, 40.0, 20.0)},
        "real": {"wuji": row(64.0, 48.0, 66.0)},
        "calibration": {},
        "table2": {m: {"hz_median": hz} for m, hz in zip(methods, (5000.0, 2000.0, 100.0))},
    }
    checks = ordering(summary, ["wuji", "leap"], methods)
    check = lambda words: next(c for c in checks if words in c["claim"])  # noqa: E731
    assert check("every hand, end to end")["holds"] and check("every hand, mapper level")["holds"]
    real = check("real recording")
    assert real["fails_on"] == ["wuji vs Optimization (vector)"] and not real["holds"] and real["measured"]
    spread = check("seed spread")
    assert spread["fails_on"] == ["wuji", "leap"] and spread["ratios"] == {"wuji": 5.0, "leap": 5.0}
    summary["real"] = {}  # no real-data run: no such check
    assert not any("real" in c["claim"] for c in ordering(summary, ["wuji", "leap"], methods))


def test_cli_rejects_an_unknown_hand(capsys):
    assert main(["bench", "--quick", "--hands", "no-such-hand"]) == 2
    assert "no-such-hand" in capsys.readouterr().err


def test_cli_rejects_cuda_without_a_gpu_before_any_work(tmp_path, capsys):
    import torch

    if torch.cuda.is_available():
        pytest.skip("a CUDA GPU is present")
    assert (
        main(
            [
                "bench",
                "--quick",
                "--device",
                "cuda",
                "--out",
                str(tmp_path / "docs"),
                "--cache",
                str(tmp_path / "cache"),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "no CUDA GPU" in err and err.count("\n") == 1
    assert not (tmp_path / "docs").exists() and not (tmp_path / "cache").exists()


def test_the_training_device_reaches_both_learning_methods_and_geort_comes_back_to_the_cpu(monkeypatch):
    """`--device` trains on the GPU, but every method is evaluated and timed on the CPU (Table 2)."""
    import torch

    from lerobot_anydexrt.bench import methods
    from lerobot_anydexrt.bench.protocol import TrainingSet

    seen = {}

    class Trained:
        train_seconds, fk_error_mm = {"fk": 0.0, "ik": 0.0}, 0.0
        retarget = map_fingertips = None

        def cpu(self):
            seen["geort back on"] = "cpu"
            return self

    def fake_geort(hand, tips, config, progress, fk_dir=None):
        seen["geort"] = config.device
        return Trained()

    def fake_train(hand, human, anchors, config, contact_data=None):
        seen["anydexrt"] = config.device
        raise RuntimeError("stop after the config")

    monkeypatch.setattr(methods, "train_geort", fake_geort)
    monkeypatch.setattr(methods, "train", fake_train)
    context = methods.FitContext(device="cuda")
    data = TrainingSet(human=SimpleNamespace(fingertips=np.zeros((4, 5, 3))), anchors=None, contact=None)
    methods.fit_geort(None, data, 0, QUICK, context)
    with pytest.raises(RuntimeError, match="stop after the config"):
        methods.fit_anydexrt(None, data, 0, QUICK, context)
    assert seen == {"geort": "cuda", "geort back on": "cpu", "anydexrt": "cuda"}
    assert torch.device(methods.FitContext().device).type == "cpu"  # the default


def test_tiny_study_writes_the_page_and_resumes_from_the_cache(tmp_path):
    from lerobot_anydexrt.bench.study import run_study

    out, cache = tmp_path / "docs", tmp_path / "cache"
    first = run_study(TINY, ["wuji"], METHODS, out, cache, "anydexrt bench --tiny", progress=False)
    assert not first.failed, first.failed
    page = first.page.read_text()
    assert "This is a `tiny` run" in page and "`anydexrt bench --tiny`" in page
    assert "training on cpu (evaluation and timing on the CPU)" in page
    for section in (
        "Table 1",
        "Table 2",
        "Calibration sensitivity",
        "Stability over seeds",
        "Coverage and pinch",
        "published ordering",
    ):
        assert section in page
    for figure in ("bench-calibration.png", "bench-stability.png", "bench-clouds-wuji.png"):
        assert (out / "figures" / figure).stat().st_size > 1000
        assert f"figures/{figure}" in page

    data = json.loads((out / "benchmarks.json").read_text())
    assert report.render(data) == page  # the page re-renders from its JSON alone
    t1 = data["summary"]["table1"]["wuji"]
    assert t1["anydexrt"]["seeds"] == 2 and t1["anydexrt"]["lmc"]["std"] is not None
    assert t1["optimization-vector"]["seeds"] == 1 and t1["optimization-vector"]["lmc"]["std"] is None
    assert t1["optimization-vector"]["mapper_lmc"]["mean"] is None  # no mapper: not reported at that level
    assert -100 <= t1["anydexrt"]["mapper_lmc"]["mean"] <= 100
    assert t1["geort"]["stability_mm"] > 0
    speed = data["summary"]["table2"]
    assert speed["anydexrt"]["hz_median"] > 0
    assert "| AnyDexRT | 0 | 33 | none / points_per_epoch" in page  # none set per hand, 33 tuned once
    assert f"the mean over their {TINY.seeds} seed(s)" in page
    curve = data["summary"]["calibration"]["y"]["dexpilot"]["end_to_end"]
    assert set(curve) == {"0.0", "90.0"} and None not in curve.values()

    again = run_study(TINY, ["wuji"], METHODS, out, cache, "anydexrt bench --tiny", progress=False)
    rerun = json.loads((out / "benchmarks.json").read_text())["run"]
    assert rerun["tasks_run"] == 0 and rerun["tasks_cached"] == len(first.results)
    assert again.summary["table1"] == first.summary["table1"]


def test_tasks_run_in_worker_processes_give_the_serial_results(tmp_path):
    """`--jobs 2`: the same numbers as one process with the same thread count, each cached once."""
    import os

    import torch

    from lerobot_anydexrt.bench.runner import Runner

    size = replace(TINY, seeds=1)
    tasks = plan(["wuji"], ["anydexrt", "optimization-vector"], size, real=False)[:2]
    threads = torch.get_num_threads()
    torch.set_num_threads(max(1, (os.cpu_count() or 1) // 2))
    try:
        serial = Runner(size, ResultCache(tmp_path / "serial"), progress=False).run(tasks)
    finally:
        torch.set_num_threads(threads)
    parallel = Runner(size, ResultCache(tmp_path / "parallel"), progress=False).run(tasks, jobs=2)
    for task in tasks:
        a, b = serial[task.key], parallel[task.key]
        assert "error" not in b, b
        assert (a["end_to_end"], a.get("mapper")) == (b["end_to_end"], b.get("mapper"))
        assert ResultCache(tmp_path / "parallel").get(task.key) == json.loads(json.dumps(b))


def test_a_run_out_of_time_writes_a_partial_page_and_resumes(tmp_path):
    """`--stop-after`: no task starts after the budget; the page says what is missing; the next run finishes."""
    from lerobot_anydexrt.bench.study import run_study

    size = replace(TINY, seeds=1)
    out, cache = tmp_path / "docs", tmp_path / "cache"
    methods = ["anydexrt", "optimization-vector"]
    partial = run_study(
        size, ["wuji"], methods, out, cache, "anydexrt bench --tiny", progress=False, stop_after_s=0.0, jobs=2
    )
    assert partial.results == {} and partial.planned == len(plan(["wuji"], methods, size, real=False))
    page = partial.page.read_text()
    assert f"Partial run: 0 of {partial.planned} tasks done" in page
    assert all(not c["measured"] for c in partial.summary["ordering"]) and "**holds**" not in page
    done = run_study(size, ["wuji"], methods, out, cache, "anydexrt bench --tiny", progress=False)
    assert len(done.results) == done.planned and not done.failed
    assert "Partial run" not in done.page.read_text()
    assert all(c["measured"] and not c["not_measured"] for c in done.summary["ordering"])
