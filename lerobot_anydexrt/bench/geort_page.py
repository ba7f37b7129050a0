"""The page of `geort_check`, rendered from its JSON alone (presentation: no result is computed here)."""

from __future__ import annotations

from typing import Any

PAGE = "bench-geort.md"


def _claims(hand: dict[str, Any]) -> list[str]:
    """GeoRT's qualitative claims, checked on the longest run of `hand`."""
    last, vector = hand["geort"][-1], hand["vector"]
    checks = [
        ("high GMC (end to end >= 90)", last["e2e_gmc"] >= 90),
        (
            "a map that spans the robot (mapped extent >= half the robot's)",
            last["mapped_extent_mm"] >= 0.5 * hand["robot_extent_mm"],
        ),
        ("real coverage (at least the vector optimizer's)", last["coverage"] >= vector["coverage"]),
        ("pinches that close (success above 0 %)", last["pinch_success"] > 0),
    ]
    return (
        [f"At {last['step']} IK steps:", ""]
        + [f"- {c}: {'holds' if ok else '**does not hold**'}" for c, ok in checks]
        + [""]
    )


def render(data: dict[str, Any]) -> str:
    """The page, from the JSON `run` writes (nothing else)."""
    run, size = data["run"], data["size"]
    lines = [
        "# GeoRT re-implementation against GeoRT's own claims",
        "",
        f"Command: `{run['command']}`  ",
        f"Date: {run['date']}; code fingerprint {run['code_fingerprint']}; machine: {run['machine']}; "
        f"torch on {run['threads']} thread(s); 1-minute load average {run['load_start']:.1f} / {run['load_end']:.1f} "
        "at the start / end (a shared machine: seconds are upper bounds).  ",
        f"Data: simulated operator 0, {size['train_frames']} training frames; {size['held_out']} held-out operators x "
        f"{size['eval_frames']} frames, {size['pinch_frames']} pinch poses each; seed {run['seed']} "
        "(one training per hand); "
        f"perturbation directions seed 0, eps 5 mm, {size['n_dirs']} directions.",
        "",
        "GeoRT's recipe (`baselines/geort.py`): per-finger FK and IK MLPs of width 128, LeakyReLU + BatchNorm1d after "
        "both hidden layers; FK Adam 5e-4, batch 256, "
        f"{size['geort_fk_epochs']} epochs on {size['geort_fk_samples']} uniform joint samples (fitted once per hand); "
        f"IK AdamW 1e-4, batch {size['geort_batch']}, loss direction + 80 chamfer + 0.1 curvature + 1.0 pinch. "
        "Each row is one run scored at that IK step (constant learning rate: what a run of that length gives). "
        "Extent: mean over fingers of the mapped tips' largest per-axis range; coverage: 5 mm voxels of the uniform "
        "fingertip workspace within 1 cm of an end-to-end tip; pinch: robot thumb-finger < 1 cm on true pinch frames.",
        "",
    ]
    for hand in data["hands"]:
        v = hand["vector"]
        lines += [
            f"## {hand['hand']}",
            "",
            f"Robot fingertip extent {hand['robot_extent_mm']:.0f} mm; neural-FK held-out error "
            f"{', '.join(f'{e:.1f}' for e in hand['fk_error_mm'])} mm per finger ({hand['fk_steps']} FK steps, "
            + (
                f"{hand['fk_seconds']:.0f} s); "
                if hand["fk_seconds"] >= 1
                else "fitted by an earlier run and loaded from the per-hand cache); "
            )
            + f"{hand['seconds_per_ik_step']:.2f} s per IK step at this run's load.",
            "",
            "| IK steps | e2e GMC | e2e LMC | mapper GMC | mapper LMC | extent mm | coverage % | pinch success % | "
            "pinch median mm | direction loss | training s |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in hand["geort"]:
            lines.append(
                f"| {r['step']} | {r['e2e_gmc']:.1f} | {r['e2e_lmc']:.1f} | "
                f"{r['mapper_gmc']:.1f} | {r['mapper_lmc']:.1f} | "
                f"{r['mapped_extent_mm']:.0f} | {100 * r['coverage']:.1f} | {100 * r['pinch_success']:.0f} | "
                f"{r['pinch_median_mm']:.0f} | {r['losses']['direction']:.3f} | {r['train_seconds']:.0f} |"
            )
        lines += [
            f"| vector optimizer | {v['e2e_gmc']:.1f} | {v['e2e_lmc']:.1f} | | | | {100 * v['coverage']:.1f} | "
            f"{100 * v['pinch_success']:.0f} | {v['pinch_median_mm']:.0f} | | |",
            "",
            *_claims(hand),
        ]
    lines += [
        "## Why the earlier re-implementation collapsed",
        "",
        "It fed raw metre coordinates (a finger moves over ~0.1 m) into plain MLPs without GeoRT's BatchNorm1d layers, "
        "so every hidden unit saw a nearly constant input and the IK answered almost the same joints for every human "
        "point: its mapped extent was 0-1 mm on all seven hands with GMC 96-99 (docs/benchmarks.md at f0eff18). The "
        "direction term is a cosine and ignores the map's scale, and the squared Chamfer term of a collapsed cloud is "
        "a few 1e-3 m^2, too weak a pull at AdamW 1e-4. BatchNorm after each hidden layer rescales the centimetre "
        "input variation to unit variance in training, which is what lets GeoRT skip input normalisation; its running "
        "statistics take ~100 steps (momentum 0.1) to forget their initial unit variance, so very short runs still "
        "look shrunk in eval mode.",
        "",
        "GeoRT's paper on Allegro reports GMC 0.94 on its own MANUS data; the shape to reproduce is high GMC with the "
        "mapped extent and coverage of a map that fills the robot's space, and pinch gaps that close.",
        "",
    ]
    return "\n".join(lines)
