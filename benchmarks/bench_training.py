"""Training time and converged mapper quality per hand, and the loss ablation on Wuji -> docs/bench-training.md.

Protocol (simulated operators, the `manus` simulated glove):
- training: operator 0 of population 0 records `--frames` free-motion frames (synergies, single-digit
  sweeps, uniform poses) and performs the paper's anchors through the same glove session; the contact
  classifier gets 2000 labelled pinch / non-pinch poses of the same operator and glove;
- evaluation, mapper level (f_m before the solver, `metrics.mapper_level`): GMC / LMC with eps = 5 mm and
  4 random directions per sample, on (a) a fresh recording of the training operator and (b) recordings
  of held-out operators 5, 6 and 7 (other hand sizes and joint ranges, their own glove sessions), each
  scaled to the training hand's palm length, as `Retargeter.set_operator` does at run time;
- beside LMC (a collapsed map reads well on mapper LMC alone): the mapped extent (largest per-axis range
  of the mapped held-out tips, mm, mean over fingers) next to the human and robot extents, and the
  anchor error (mean distance between mapped human anchors and their robot partners, mm).
Timing is `TrainedRetargeter.train_seconds` (sample table already cached), torch's default threads.

    .venv/bin/python benchmarks/bench_training.py            # all hands + ablation
    .venv/bin/python benchmarks/bench_training.py --hands wuji --no-ablation --lengths 10 40 \
        --out docs/bench-training-length.md                    # training-length sensitivity
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("ANYDEXRT_HAND_DIR", str(ROOT.parent / "shared" / "hands"))

from lerobot_anydexrt.bench.protocol import training_set  # noqa: E402
from lerobot_anydexrt.hands import builtin_hands, load_hand  # noqa: E402
from lerobot_anydexrt.hands.tables import sample_table  # noqa: E402
from lerobot_anydexrt.human.data import scaled  # noqa: E402
from lerobot_anydexrt.human.glove import SimulatedGlove  # noqa: E402
from lerobot_anydexrt.human.hand_size import operator_palm_length  # noqa: E402
from lerobot_anydexrt.human.operator import SimulatedOperator  # noqa: E402
from lerobot_anydexrt.metrics import mapper_level, motion_consistency  # noqa: E402
from lerobot_anydexrt.retarget.robot_anchors import anchor_pairs  # noqa: E402
from lerobot_anydexrt.retarget.simulated_guidance import simulated_free_motion  # noqa: E402
from lerobot_anydexrt.retarget.training import TrainConfig, train  # noqa: E402

HELD_OUT = (5, 6, 7)
# Labelled pinch / non-pinch poses of the training operator for the contact classifier.
CONTACT_POSES = 2000
ABLATION = {
    "P-Chamfer": dict(ablate=("distance", "motion", "anchor")),
    "+ distance": dict(ablate=("motion", "anchor")),
    "+ motion": dict(ablate=("anchor",)),
    "+ anchors (AnyDexRT)": dict(),
    "full two-way Chamfer (all terms)": dict(full_chamfer=True),
}


def recording(index: int, n: int, seed: int):
    op = SimulatedOperator.create(index)
    glove = SimulatedGlove(op, seed=seed)
    return op, glove, simulated_free_motion(op, glove, n, np.random.default_rng(seed))


def quality(trained, hand, table, anchors, tests) -> dict:
    n_f = len(hand.fingers)
    respond = mapper_level(trained.map_fingertips, table.tips, table.frames)
    out = {}
    for name, data in tests.items():
        res = motion_consistency(respond, data.fingertips, data.frames, eps=0.005, n_dirs=4, seed=0)
        out[name] = {"gmc": res.gmc, "lmc": res.lmc, "per_finger_lmc": np.round(res.per_finger_lmc, 1).tolist()}
    held = np.concatenate([tests[k].fingertips for k in tests if k != "training operator"])
    mapped = trained.map_fingertips(held)
    out["mapped_extent_mm"] = float(np.ptp(mapped, axis=0).max(-1).mean() * 1000)
    out["human_extent_mm"] = float(np.ptp(held[:, :n_f], axis=0).max(-1).mean() * 1000)
    out["robot_extent_mm"] = float(np.ptp(table.tips, axis=0).max(-1).mean() * 1000)
    human_a, robot_a = anchor_pairs(hand, anchors)
    errors = []
    for f, (h, r) in enumerate(zip(human_a, robot_a)):
        x = np.zeros((len(h), 5, 3))
        x[:, f] = h
        errors.append(np.linalg.norm(trained.map_fingertips(x)[:, f] - r, axis=-1).mean())
    out["anchor_error_mm"] = float(np.mean(errors) * 1000)
    out["anchor_error_per_finger_mm"] = np.round(np.array(errors) * 1000, 1).tolist()
    return out


def run_one(hand_name: str, config: TrainConfig, inputs, tests) -> dict:
    hand = load_hand(hand_name)
    # Cached before timing.
    table = sample_table(hand, sampler=config.constants.robot_sampler, n=config.robot_table_size)
    human, anchors, contact = inputs
    trained = train(hand, human, anchors, config, contact_data=contact)
    return {
        "hand": hand_name,
        "train_seconds": trained.train_seconds,
        "steps": config.total_steps,
        "final_losses": trained.history[-1],
        **quality(trained, hand, table, anchors, tests),
    }


def _mean_held_out(row: dict, key: str) -> float:
    return float(np.mean([row[f"operator {k}"][key] for k in HELD_OUT]))


def markdown(
    rows: list[dict], ablation: list[dict], lengths: list[dict], args: argparse.Namespace, config: TrainConfig
) -> str:
    cpu = platform.processor() or platform.machine()
    lines = [
        "# Training: time per hand and converged mapper quality",
        "",
        f"Generated by `{' '.join(['.venv/bin/python', 'benchmarks/bench_training.py', *sys.argv[1:]])}` on "
        f"{datetime.date.today().isoformat()}; machine: {os.cpu_count()} CPU cores ({cpu}), torch "
        f"{torch.__version__} with {torch.get_num_threads()} thread(s); 1-minute load average {args.load[0][0]:.1f} "
        f"at the start and {args.load[1][0]:.1f} at the end (a load near 1 is this job alone; more means other jobs "
        "shared the cores and times are upper bounds).",
        "",
        f"Settings: the defaults of `TrainConfig` - {config.epochs} epochs x {config.points_per_epoch} resampled "
        f"human points per finger = {config.total_steps} Adam steps of batch {config.batch_size}, lr "
        f"{config.constants.lr:g} with cosine decay to {config.constants.lr * config.constants.lr_final_ratio:g}, "
        f"anchor batch {config.constants.anchor_batch}, distance groups of {config.constants.distance_group}, hand "
        f"sizes {list(config.hand_scales)}, {config.constants.robot_sampler} table of {config.robot_table_size} "
        f"samples; the contact classifier takes {config.constants.contact_steps_per_step} steps of "
        f"{config.constants.contact_batch} per mapper step, its weights averaged with decay {config.contact_decay:g} "
        f"(included in the time). Training data: simulated operator 0, {args.frames} glove frames of free motion, "
        "its own anchors (K0 = 5, P2 to 50 / 100), 2000 labelled pinch poses. Mapper level, eps = 5 mm, random "
        "directions; each test operator's hand scaled to the training hand's palm length (the runtime's size match; "
        "see the script's docstring).",
        "",
        "| hand | train s | steps | LMC train op | GMC / LMC held-out ops | LMC per finger (held-out op 5) | mapped "
        "/ human / robot extent mm | anchor error mm |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['hand']} | {r['train_seconds']:.1f} | {r['steps']} | {r['training operator']['lmc']:.1f} | "
            f"{_mean_held_out(r, 'gmc'):.1f} / {_mean_held_out(r, 'lmc'):.1f} | {r['operator 5']['per_finger_lmc']} "
            f"| {r['mapped_extent_mm']:.0f} / {r['human_extent_mm']:.0f} / {r['robot_extent_mm']:.0f} | "
            f"{r['anchor_error_mm']:.1f} |"
        )
    if ablation:
        lines += [
            "",
            "## Ablation on Wuji (the paper's Table 3; paper LMC: 4.1 / 83.8 / 89.1 / 92.3)",
            "",
            "Same data and settings; terms switched with `TrainConfig(ablate=..., full_chamfer=...)` (the "
            "+ anchors row is the Wuji run above).",
            "",
            "| objective | LMC train op | GMC / LMC held-out ops | mapped extent mm | anchor error mm | train s |",
            "|---|---|---|---|---|---|",
        ]
        for r in ablation:
            lines.append(
                f"| {r['variant']} | {r['training operator']['lmc']:.1f} | {_mean_held_out(r, 'gmc'):.1f} / "
                f"{_mean_held_out(r, 'lmc'):.1f} | {r['mapped_extent_mm']:.0f} | {r['anchor_error_mm']:.1f} | "
                f"{r['train_seconds']:.1f} |"
            )
    if lengths:
        lines += [
            "",
            "## Training length on Wuji (epochs of the default points per epoch; everything else default)",
            "",
            "| epochs | steps | LMC train op | GMC / LMC held-out ops | mapped extent mm | anchor error mm | train s |",
            "|---|---|---|---|---|---|---|",
        ]
        for r in lengths:
            lines.append(
                f"| {r['epochs']} | {r['steps']} | {r['training operator']['lmc']:.1f} | "
                f"{_mean_held_out(r, 'gmc'):.1f} / {_mean_held_out(r, 'lmc'):.1f} | {r['mapped_extent_mm']:.0f} | "
                f"{r['anchor_error_mm']:.1f} | {r['train_seconds']:.1f} |"
            )
    lines += ["", f"Raw numbers: `{Path(args.out).with_suffix('.json').name}` beside this file.", ""]
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--hands", nargs="+", default=sorted(builtin_hands("right"), key=lambda h: h != "wuji"))
    parser.add_argument("--frames", type=int, default=5000, help="glove frames of the training recording")
    parser.add_argument("--no-ablation", action="store_true")
    parser.add_argument(
        "--lengths", nargs="*", type=int, default=[], metavar="EPOCHS", help="also train Wuji for these epoch counts"
    )
    parser.add_argument("--threads", type=int, default=None, help="torch CPU threads (default: torch's own choice)")
    parser.add_argument("--out", default=str(ROOT / "docs" / "bench-training.md"))
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    load_before = os.getloadavg()
    config = TrainConfig(progress=False)
    train_set = training_set(args.frames, CONTACT_POSES)
    inputs = (train_set.human, train_set.anchors, train_set.contact)
    # the training operator's fresh recording comes from another glove session: the same person, new data
    tests = {"training operator": recording(0, 1000, seed=7)[2]}
    tests |= {f"operator {k}": recording(k, 1000, seed=k)[2] for k in HELD_OUT}
    palm = operator_palm_length(train_set.human.keypoints)  # the size match of the runtime, on the data
    tests = {name: scaled(data, palm / operator_palm_length(data.keypoints)) for name, data in tests.items()}
    out = Path(args.out)
    rows: list[dict] = []
    ablation: list[dict] = []
    lengths: list[dict] = []

    def write() -> None:  # after every run, so an interrupted benchmark keeps what it measured
        args.load = (load_before, os.getloadavg())
        out.write_text(markdown(rows, ablation, lengths, args, config))
        out.with_suffix(".json").write_text(
            json.dumps({"hands": rows, "ablation": ablation, "lengths": lengths}, indent=1)
        )

    for hand_name in tqdm(args.hands, desc="hands"):
        rows.append(run_one(hand_name, config, inputs, tests))
        write()
    if not args.no_ablation:
        for variant, kw in tqdm(ABLATION.items(), desc="ablation"):
            reuse = next((r for r in rows if r["hand"] == "wuji"), None) if not kw else None
            result = reuse if reuse is not None else run_one("wuji", TrainConfig(progress=False, **kw), inputs, tests)
            ablation.append({"variant": variant, **result})
            write()
    for epochs in tqdm(args.lengths, desc="lengths"):
        lengths.append({"epochs": epochs, **run_one("wuji", TrainConfig(progress=False, epochs=epochs), inputs, tests)})
        write()
    print(out.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
