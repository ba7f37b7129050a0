"""`docs/benchmarks.md`, its figures and the raw numbers, all written from one run's results.

Every number in the page is formatted from the summary (`summary.summarise`) of the cached task results;
nothing is typed in. The page states the command, the run size (quick runs are labelled as such), the
machine, the versions and the date, and restates the paper's ordering claims as checks on these numbers.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from lerobot_anydexrt.baselines.geort import GeoRTConfig
from lerobot_anydexrt.bench import figures
from lerobot_anydexrt.bench.hyperparameters import PER_HAND, TUNED
from lerobot_anydexrt.bench.methods import METHODS
from lerobot_anydexrt.bench.protocol import TRAINING_OPERATOR
from lerobot_anydexrt.bench.runner import ABLATION_HAND, CALIBRATION_HAND, DEFAULT
from lerobot_anydexrt.bench.sizes import FULL, BenchSize
from lerobot_anydexrt.bench.summary import Results
from lerobot_anydexrt.provenance import code_fingerprint

TABLE3_LABELS = {
    "ablate-p-chamfer": "P-Chamfer",
    "ablate-distance": "+ distance",
    "ablate-motion": "+ motion",
    DEFAULT: "+ anchors (AnyDexRT)",
    "full-chamfer": "full two-way Chamfer (all terms)",
}
# The paper's published figures (anydexrt.tex, Tables 1-3), quoted beside ours for comparison; its human
# data came from a glove and its level (mapper or end to end) is not stated, so compare orderings.
PAPER = {
    "table1_average": {"optimization-vector": (62.0, 52.2), "geort": (78.3, 59.8), "anydexrt": (79.9, 90.2)},
    "speed_hz": {"optimization-vector": 93.4, "geort": 281.7, "anydexrt": 293.0},
    "hyperparameters": {"optimization-vector": ">= 10", "geort": "4", "anydexrt": "3"},
    "ablation_lmc": {"ablate-p-chamfer": 4.1, "ablate-distance": 83.8, "ablate-motion": 89.1, DEFAULT: 92.3},
}
_PACKAGES = ("lerobot_teleoperator_anydexrt", "lerobot", "torch", "numpy", "scipy", "dex-retargeting", "pin", "nlopt")


def _num(stat: dict[str, Any] | float | None, digits: int = 1, scale: float = 1.0) -> str:
    """`mean ± std` (std only over several seeds), `mean`, or `n/a`."""
    if isinstance(stat, dict):
        if stat["mean"] is None:
            return "n/a"
        text = f"{stat['mean'] * scale:.{digits}f}"
        return text + (f" ± {stat['std'] * scale:.{digits}f}" if stat.get("std") is not None else "")
    return "n/a" if stat is None else f"{stat * scale:.{digits}f}"


def _pair(c: dict[str, Any], a: str, b: str) -> str:
    if c.get("errors"):
        return "failed: " + "; ".join(c["errors"])
    return f"{_num(c[a])} / {_num(c[b])}"


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def machine() -> dict[str, Any]:
    import torch

    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "blas_threads_env": {
            k: os.environ.get(k, "unset") for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
        },
    }


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return [
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *["| " + " | ".join(r) + " |" for r in rows],
        "",
    ]


def _ordering_lines(checks: list[dict[str, Any]]) -> list[str]:
    lines = []
    for c in checks:
        missing = c.get("not_measured", [])
        if c["fails_on"]:
            verdict, detail = "**does not hold**", f" (fails: {', '.join(c['fails_on'])})"
        elif not c.get("measured", True):
            verdict, detail = "**not measured yet**", ""
        elif missing:
            verdict, detail = "**holds where measured**", f" (not measured yet: {', '.join(missing)})"
        else:
            verdict, detail = "**holds**", ""
        extra = ""
        if "ratios" in c:
            extra = "; ratios: " + ", ".join(
                f"{METHODS[k].label if k in METHODS else k} {'n/a' if v is None else f'{v:.1f}×'}"
                for k, v in c["ratios"].items()
            )
        if "largest_drop" in c:
            extra = "; largest LMC drop: " + ", ".join(
                f"{METHODS[k].label} {_num(v)}" for k, v in c["largest_drop"].items()
            )
        lines.append(f"- {c['claim']}: {verdict}{detail}{extra}.")
    return lines + [""]


# Fewer pinch frames than this in the real recording's scored part make its pinch success an anecdote, not a rate.
_FEW_PINCH_FRAMES = 20


def _real_pinch_note(real: dict[str, Any]) -> str:
    counts = {c["pinch_n"]["mean"] for row in real.values() for c in row.values()} - {None}
    if not counts:
        return "Pinch frames scored: not measured yet."
    n, most = int(min(counts)), int(max(counts))
    note = f"Pinch frames scored: {n}" + ("" if n == most else f" to {most}") + " (the same recording for every hand)"
    if n < _FEW_PINCH_FRAMES:
        note += (
            "; with so few, these pinch figures are single observations, not rates "
            "(Table 1's pinch success is the measure)"
        )
    return note + "."


def _operator_list(operators: list[dict[str, Any]]) -> str:
    return ", ".join(f"{o['operator']} (hand scale {o['hand_scale']:.2f})" for o in operators)


@dataclass(frozen=True)
class _Page:
    """What every section of the page reads."""

    summary: dict[str, Any]
    run: dict[str, Any]
    size: BenchSize
    figures: dict[str, str]

    def parts(self) -> tuple:
        hands, methods = self.run["hands"], self.run["methods"]
        labels = [METHODS[m].label for m in methods]
        mapped = [m for m in methods if self.summary["average"][m]["mapper_lmc"] is not None]
        return (
            self.summary,
            self.run,
            self.size,
            self.figures,
            hands,
            methods,
            labels,
            self.summary["table1"],
            self.size.name != "full",
            mapped,
        )


def _header(page: _Page) -> list[str]:
    """Title, run-size and partial-run notes, and the provenance lines."""
    summary, run, size, figure_names, hands, methods, labels, t1, quick, mapped = page.parts()
    lines = [
        "# Benchmarks: AnyDexRT against GeoRT and dex-retargeting (the paper's Table 1-3 and figures)",
        "",
        *(
            [
                f"> **This is a `{size.name}` run** ({size.seeds} seed(s), {size.anydexrt_steps} AnyDexRT steps, "
                f"{size.geort_steps} GeoRT IK steps, {size.eval_frames} frames per held-out operator): fewer seeds, "
                "samples and "
                "steps than the full study, same code path. Regenerate the full study with the same command without "
                "`--quick`."
                + (
                    f" GeoRT gets {size.geort_steps} IK steps of batch {size.geort_batch} here (the full study "
                    f"{FULL.geort_steps} of 2048, its schedule {GeoRTConfig().steps}): its rows are a smoke reading, "
                    "not a fair measure of GeoRT (docs/bench-geort.md has it at longer runs)."
                ),
                "",
            ]
            if quick
            else []
        ),
        *(
            [
                f"> **Partial run: {run['tasks_done']} of {run['tasks']} tasks done** (the run was given a time "
                "budget). "
                "Tables show the tasks done (`n` counts the seeds of each cell); cells of tasks not run yet are "
                "empty, and "
                "the ordering checks cover only what is there. The same command resumes from the cache.",
                "",
            ]
            if run.get("tasks_done", run["tasks"]) < run["tasks"]
            else []
        ),
        f"Command: `{run['command']}`  ",
        f"Date: {run['date']}; wall time of this invocation {run['wall_seconds'] / 60:.1f} min ({run['tasks_run']} "
        "task(s) run, "
        f"{run['tasks_cached']} from the cache); the {run.get('tasks_done', run['tasks'])} tasks done took "
        f"{run['task_seconds'] / 60:.1f} min in all (sum of their wall times).  ",
        f"Machine: {run['machine']['processor']}, {run['machine']['cpu_count']} logical CPUs, "
        + (
            f"{run['jobs']} tasks at once (worker processes sharing the threads), "
            if run.get("jobs", 1) > 1
            else f"torch threads {run['machine']['torch_threads']}, "
        )
        + f"training on {run.get('training_device', 'cpu')} (evaluation and timing on the CPU); "
        f"1-minute load average {run['load'][0]:.1f} / {run['load'][1]:.1f} at the start / end of this invocation"
        + (
            f", {min(run['task_load']):.1f}-{max(run['task_load']):.1f} at the end of the tasks"
            if run["task_load"]
            else ""
        )
        + " (shared machine: times are upper bounds).  ",
        f"Code fingerprint {run.get('code_fingerprint', 'not recorded')} (`provenance.code_fingerprint`, the "
        f"result-computing code); seeds 0-{size.seeds - 1} of the stochastic methods, perturbation directions seed 0; "
        f"data: simulated operator {TRAINING_OPERATOR} for training, {size.held_out} held-out operators for testing"
        + (f", the recording `{run['real_data']}`" if run.get("real_data") else "")
        + ".  ",
        "Versions: " + ", ".join(f"{k} {v}" for k, v in run["versions"].items()) + ".",
        "",
    ]
    return lines


def _protocol(page: _Page) -> list[str]:
    """What was trained on what, and how it was scored."""
    summary, run, size, figure_names, hands, methods, labels, t1, quick, mapped = page.parts()
    lines = [
        "## Protocol",
        "",
        f"- Training data (learning methods): simulated operator {TRAINING_OPERATOR} with the `manus` simulated glove, "
        f"{size.train_frames} free-motion frames, the paper's anchors through the same glove, {size.contact_poses} "
        "labelled pinch poses. "
        "GeoRT trains on the same fingertips (raw metres, shared wrist frame); the optimisers are configured from the "
        "hand model "
        "(offline protocol: no filter, no temporal term, fixed initial guess).",
        f"- Test data: {size.held_out} held-out operators ({_operator_list(run['operators'])}), "
        f"each {size.eval_frames} trajectory frames through their own glove session, and {size.pinch_frames} labelled "
        "pinch poses; "
        f"each operator's hand scaled about the wrist to the training hand's palm length (factors "
        f"{', '.join(f'{o.get("size_factor", 1.0):.3f}' for o in run['operators'])}; "
        "`Retargeter.set_operator` at run time), "
        "the same frames for every method.",
        f"- GMC / LMC: eps = 5 mm, {size.n_dirs} random directions per frame and finger (seed 0 for every method), "
        "averaged per finger, "
        "then over fingers, then over operators. **End to end** = FK of the solved joints (what the robot does); "
        "**mapper** = the "
        "mapped tips before the solver (frame of the nearest human-like robot sample), only for methods with a mapper.",
        f"- Seeds: {size.seeds} for the stochastic methods (mean ± sample std); the optimisers are deterministic (one "
        "run).",
        f"- AnyDexRT: default `TrainConfig` for {size.anydexrt_steps} steps; GeoRT as published (per-finger FK and IK "
        "MLPs of "
        "width 128 with LeakyReLU + BatchNorm1d, loss weights 1 / 80 / 0.1 / 1, IK AdamW 1e-4): its neural FK fitted "
        "once per "
        f"hand ({size.geort_fk_epochs} epochs of batch 256 on {size.geort_fk_samples} uniform samples, Adam 5e-4), "
        f"{size.geort_steps} IK steps of batch {size.geort_batch} (its schedule: {GeoRTConfig().steps} steps of 2048).",
        "",
    ]
    return lines


def _table1(page: _Page) -> list[str]:
    """Table 1 at both levels, and the zero responses."""
    summary, run, size, figure_names, hands, methods, labels, t1, quick, mapped = page.parts()
    lines = [
        "## Table 1: motion consistency on held-out operators",
        "",
        "End to end, GMC / LMC (%):",
        "",
        *_table(
            ["hand", *labels],
            [[h, *[_pair(t1[h][m], "gmc", "lmc") for m in methods]] for h in hands]
            + [
                [
                    "**average**",
                    *[f"{_num(summary['average'][m]['gmc'])} / {_num(summary['average'][m]['lmc'])}" for m in methods],
                ]
            ],
        ),
    ]
    lines += [
        "The paper's average row (GMC / LMC): "
        + ", ".join(f"{METHODS[m].label} {g} / {lmc}" for m, (g, lmc) in PAPER["table1_average"].items())
        + " (Optimization is its vector optimizer).",
        "",
    ]
    mapped = [m for m in methods if summary["average"][m]["mapper_lmc"] is not None]
    if mapped:
        lines += [
            "Mapper level, GMC / LMC (%), with the mapped extent (mean per-finger range, mm) beside it:",
            "",
            *_table(
                [
                    "hand",
                    *[f"{METHODS[m].label} GMC / LMC" for m in mapped],
                    *[f"{METHODS[m].label} extent" for m in mapped],
                ],
                [
                    [
                        h,
                        *[_pair(t1[h][m], "mapper_gmc", "mapper_lmc") for m in mapped],
                        *[_num(t1[h][m]["mapped_extent_mm"], 0) for m in mapped],
                    ]
                    for h in hands
                ]
                + [
                    [
                        "**average**",
                        *[
                            f"{_num(summary['average'][m]['mapper_gmc'])} / {_num(summary['average'][m]['mapper_lmc'])}"
                            for m in mapped
                        ],
                        *[""] * len(mapped),
                    ]
                ],
            ),
        ]
    lines += [
        "Zero responses (share of perturbations the robot tip does not follow, end to end):",
        "",
        *_table(
            ["hand", *labels], [[h, *[_num(t1[h][m]["zero_response"], 1, 100) + " %" for m in methods]] for h in hands]
        ),
    ]
    return lines


def _coverage_pinch(page: _Page) -> list[str]:
    """Coverage and pinch success per hand."""
    summary, run, size, figure_names, hands, methods, labels, t1, quick, mapped = page.parts()
    lines = [
        "## Coverage and pinch success",
        "",
        "C-space coverage (%, end-to-end tips of the held-out trajectories, 5 mm voxels, 1 cm radius) / pinch success "
        "(%, robot "
        "thumb-finger < 1 cm on true human pinch frames, glove-measured input) / its median robot gap (mm):",
        "",
        *_table(
            ["hand", *labels],
            [
                [
                    h,
                    *[
                        f"{_num(t1[h][m]['coverage'], 1, 100)} / {_num(t1[h][m]['pinch_success'], 0, 100)} / "
                        f"{_num(t1[h][m]['pinch_median_mm'], 0)}"
                        for m in methods
                    ],
                ]
                for h in hands
            ]
            + [
                [
                    "**average**",
                    *[
                        f"{_num(summary['average'][m]['coverage'], 1, 100)} / "
                        f"{_num(summary['average'][m]['pinch_success'], 0, 100)} / "
                        f"{_num(summary['average'][m]['pinch_median_mm'], 0)}"
                        for m in methods
                    ],
                ]
            ],
        ),
    ]
    return lines


def _table2(page: _Page) -> list[str]:
    """Table 2: hyper-parameters and speed."""
    summary, run, size, figure_names, hands, methods, labels, t1, quick, mapped = page.parts()
    lines: list[str] = []
    t2 = summary["table2"]
    lines += [
        "## Table 2: hyper-parameters and speed",
        "",
        f"Per-frame stateful call, batch 1, torch limited to one thread, {size.latency_frames} held-out frames in "
        "order, measured in "
        f"this run (hand {next(iter(t2.values()))['hand']}; for the stochastic methods the mean over their "
        f"{size.seeds} seed(s), the optimisers one run with dex-retargeting's teleoperation settings). "
        "Hyper-parameters: **per hand** = what a user sets for each new hand beyond the hand spec every method reads "
        "(URDF, fingertip links, finger joint groups); **tuned** = chosen once by measurement and used on every hand.",
        "",
        *_table(
            [
                "method",
                "# per hand",
                "# tuned",
                "set per hand / tuned",
                "Hz (median)",
                "Hz (p95 frame)",
                "median Hz over hands",
            ],
            [
                [
                    METHODS[m].label,
                    str(len(PER_HAND[m])),
                    str(len(TUNED[m])),
                    (", ".join(PER_HAND[m]) or "none") + " / " + ", ".join(TUNED[m]),
                    _num(t2[m]["hz_median"], 0),
                    _num(t2[m]["hz_p95"], 0),
                    _num(t2[m]["hz_median_all_hands"], 0),
                ]
                for m in methods
            ],
        ),
    ]
    lines += [
        "The paper: "
        + ", ".join(
            f"{METHODS[m].label} {PAPER['hyperparameters'][m]} HP at {hz} Hz" for m, hz in PAPER["speed_hz"].items()
        )
        + ".",
        "",
    ]
    scaling = {h: t1[h][m]["scaling_factor"] for h in hands for m in methods if t1[h][m]["scaling_factor"] is not None}
    if scaling:
        lines += [
            "dex-retargeting `scaling_factor` per hand (the per-hand tuning it needs): "
            + ", ".join(f"{h} {v:g}" for h, v in scaling.items())
            + ".",
            "",
        ]
    return lines


def _table3(page: _Page) -> list[str]:
    """Table 3: the ablation on the ablation hand."""
    summary, run, size, figure_names, hands, methods, labels, t1, quick, mapped = page.parts()
    lines: list[str] = []
    if summary["table3"]:
        t3 = summary["table3"]
        lines += [
            f"## Table 3: ablation on {ABLATION_HAND}",
            "",
            f"AnyDexRT with loss terms switched off ({size.ablation_seeds} seed(s) per variant; the full method is "
            "the Table 1 run).",
            "",
            *_table(
                ["objective", "LMC end to end", "GMC end to end", "mapper LMC", "mapped extent mm", "paper LMC"],
                [
                    [
                        TABLE3_LABELS[v],
                        _num(c["lmc"]),
                        _num(c["gmc"]),
                        _num(c["mapper_lmc"]),
                        _num(c["mapped_extent_mm"], 0),
                        _num(PAPER["ablation_lmc"].get(v)),
                    ]
                    for v, c in t3.items()
                ],
            ),
        ]
    return lines


def _calibration(page: _Page) -> list[str]:
    """The calibration-sensitivity sweep."""
    summary, run, size, figure_names, hands, methods, labels, t1, quick, mapped = page.parts()
    lines: list[str] = []
    if summary["calibration"]:
        cal = summary["calibration"]
        lines += [
            f"## Calibration sensitivity ({CALIBRATION_HAND})",
            "",
            "Training and test data rotated alike about one wrist axis (a misaligned glove frame); seed 0; 0° is the "
            "Table 1 run. "
            "End-to-end LMC (%), mapper LMC in brackets:",
            "",
            f"![calibration]({figure_names['calibration']})",
            "",
        ]
        for axis, per_method in cal.items():
            degrees = list(next(iter(per_method.values()))["end_to_end"])
            lines += _table(
                [f"about {axis}", *[f"{float(d):+.0f}°" for d in degrees]],
                [
                    [
                        METHODS[m].label,
                        *[
                            _num(lv["end_to_end"][d])
                            + (f" ({_num(lv['mapper'][d])})" if lv["mapper"][d] is not None else "")
                            for d in degrees
                        ],
                    ]
                    for m, lv in per_method.items()
                ],
            )
    return lines


def _stability(page: _Page) -> list[str]:
    """Spread of the retargeted positions over seeds."""
    summary, run, size, figure_names, hands, methods, labels, t1, quick, mapped = page.parts()
    lines: list[str] = []
    lines += [
        "## Stability over seeds",
        "",
        "Spread of the retargeted (end-to-end) fingertip positions over training seeds: per frame and finger the norm "
        "of the "
        f"per-axis std over seeds, averaged over {size.stability_frames} held-out frames and the fingers (mm).",
        "",
        f"![stability]({figure_names['stability']})",
        "",
        *_table(
            ["hand", *[METHODS[m].label for m in methods if METHODS[m].stochastic]],
            [[h, *[_num(t1[h][m]["stability_mm"], 3) for m in methods if METHODS[m].stochastic]] for h in hands],
        ),
    ]
    return lines


def _real_data(page: _Page) -> list[str]:
    """The real-recording check."""
    summary, run, size, figure_names, hands, methods, labels, t1, quick, mapped = page.parts()
    lines: list[str] = []
    if summary["real"]:
        real = summary["real"]
        lines += [
            f"## Real-data check: `{run['real_data']}`",
            "",
            "Trained on the first 80 % of the recording (anchors: the simulated operator's carried into its space; "
            "contact poses: "
            "the simulated operator's), scored on the last 20 %. End to end, GMC / LMC (%), and the mapper LMC of the "
            "methods with a mapper:",
            "",
            *_table(
                ["hand", *labels, *[f"{METHODS[m].label} mapper LMC" for m in mapped]],
                [
                    [h, *[_pair(row[m], "gmc", "lmc") for m in methods], *[_num(row[m]["mapper_lmc"]) for m in mapped]]
                    for h, row in real.items()
                ],
            ),
            "Coverage (%) / pinch success (%) on the recording's own pinch frames (thumb-finger distance < 1.5 cm):",
            "",
            *_table(
                ["hand", *labels],
                [
                    [
                        h,
                        *[
                            f"{_num(row[m]['coverage'], 1, 100)} / {_num(row[m]['pinch_success'], 0, 100)}"
                            for m in methods
                        ],
                    ]
                    for h, row in real.items()
                ],
            ),
            _real_pinch_note(real),
            "",
        ]
    return lines


def _closing(page: _Page) -> list[str]:
    """Cloud figures, the ordering checks, and where the raw numbers are."""
    summary, run, size, figure_names, hands, methods, labels, t1, quick, mapped = page.parts()
    lines: list[str] = []
    lines += ["## Fingertip clouds", "", *[f"![{h}]({name})" for h, name in figure_names.items() if h in hands], ""]
    lines += ["## The published ordering, checked on these numbers", "", *_ordering_lines(summary["ordering"])]
    lines += ["Raw numbers: `benchmarks.json` beside this page (per task results in the run's cache).", ""]
    return lines


# The page's sections in order; a study that adds a table adds its section here.
SECTIONS = (
    _header,
    _protocol,
    _table1,
    _coverage_pinch,
    _table2,
    _table3,
    _calibration,
    _stability,
    _real_data,
    _closing,
)


def markdown(summary: dict[str, Any], run: dict[str, Any], size: BenchSize, figure_names: dict[str, str]) -> str:
    """The page, from the summary and the run's provenance alone (so it re-renders from its JSON)."""
    page = _Page(summary, run, size, figure_names)
    return "\n".join(line for section in SECTIONS for line in section(page))


def render(data: dict[str, Any]) -> str:
    """The page from its `benchmarks.json` alone (what `write` wrote beside it)."""
    size = BenchSize(**{k: tuple(v) if isinstance(v, list) else v for k, v in data["size"].items()})
    return markdown(data["summary"], data["run"], size, data["figures"])


def write(
    summary: dict[str, Any],
    results: Results,
    run: dict[str, Any],
    size: BenchSize,
    out: Path,
    hands_models: dict[str, Any],
) -> Path:
    """Write `benchmarks.md`, `benchmarks.json` and `figures/bench-*.png` under `out`; returns the page."""
    from lerobot_anydexrt.hands.tables import sample_table

    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    names: dict[str, str] = {}
    if summary["calibration"]:
        figures.calibration_figure(summary["calibration"], CALIBRATION_HAND, fig_dir / "bench-calibration.png")
        names["calibration"] = "figures/bench-calibration.png"
    figures.stability_figure(summary["table1"], fig_dir / "bench-stability.png")
    names["stability"] = "figures/bench-stability.png"
    for key, result in sorted(results.items()):
        if "clouds" in result and key.variant == DEFAULT:
            hand = hands_models[key.hand]
            tips = sample_table(hand).tips
            workspace = tips[:: max(1, len(tips) // 4000)]
            figures.cloud_figure(hand, result["clouds"], workspace, fig_dir / f"bench-clouds-{key.hand}.png")
            names[key.hand] = f"figures/bench-clouds-{key.hand}.png"
    page = out / "benchmarks.md"
    page.write_text(markdown(summary, run, size, names), encoding="utf-8")
    raw = [{k: v for k, v in r.items() if k not in ("positions", "clouds")} for _, r in sorted(results.items())]
    data = {"run": run, "size": asdict(size), "summary": summary, "figures": names, "tasks": raw}
    (out / "benchmarks.json").write_text(json.dumps(data, indent=1, default=_json_default), encoding="utf-8")
    return page


def _device_text(device: str) -> str:
    """ "cpu", or the GPU's name beside the device string (the page says which card trained)."""
    if device == "cpu":
        return "cpu"
    import torch

    return f"{device} ({torch.cuda.get_device_name(torch.device(device))})"


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def run_info(
    command: str, hands: list[str], methods: list[str], tests: list[Any], real_data: str | None, device: str = "cpu"
) -> dict[str, Any]:
    """What the page states about the run, before it starts (load, machine, versions, training device)."""
    return {
        "training_device": _device_text(device),
        "command": command,
        "date": datetime.datetime.now().isoformat(timespec="minutes"),
        "hands": hands,
        "methods": methods,
        "operators": [{"operator": t.name, "hand_scale": t.hand_scale, "size_factor": t.size_factor} for t in tests],
        "real_data": None if real_data is None else Path(real_data).name,
        "machine": machine(),
        "versions": versions(),
        "load": [os.getloadavg()[0]],
        "code_fingerprint": code_fingerprint(),
    }


def page_run(module: str, argv: list[str] | None, load_start: float) -> dict[str, Any]:
    """The provenance a study page's header names: its command, date, code fingerprint, machine, torch threads
    and the load at its start and end (`argv` None: this process's own arguments)."""
    import torch

    m = machine()
    return {
        "command": f"python -m {module} " + " ".join(sys.argv[1:] if argv is None else argv),
        "date": datetime.datetime.now().isoformat(timespec="minutes"),
        "code_fingerprint": code_fingerprint(),
        "machine": f"{m['processor']}, {m['cpu_count']} logical CPUs",
        "threads": torch.get_num_threads(),
        "load_start": load_start,
        "load_end": os.getloadavg()[0],
    }


def page_arguments(parser: argparse.ArgumentParser) -> None:
    """The options every study page shares: where it goes, and re-rendering it from its JSON alone."""
    parser.add_argument("--out", type=Path, default=Path("docs"))
    parser.add_argument("--render-only", action="store_true", help="rewrite the page from its JSON")


def write_page(out: Path, name: str, render: Callable[[dict[str, Any]], str], data: dict[str, Any] | None) -> Path:
    """`data` written as the JSON beside page `name` under `out` (None: keep the JSON there), then the page
    rendered from that file alone; returns the page."""
    page = out / name
    out.mkdir(parents=True, exist_ok=True)
    if data is not None:
        page.with_suffix(".json").write_text(json.dumps(data, indent=1, default=_json_default), encoding="utf-8")
    page.write_text(render(json.loads(page.with_suffix(".json").read_text(encoding="utf-8"))), encoding="utf-8")
    print(f"wrote {page}")
    return page
