"""The page of `retargeter_study`, rendered from its JSON alone (presentation: no result is computed here)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from lerobot_anydexrt.bench.summary import spread_mm

PAGE = "retargeter.md"
DEFAULT_SOLVER = "blend (default)"
LMC_STD_BAR, SPREAD_BAR_MM, ROTATION_BAR, PINCH_BAR = 0.5, 2.0, 2.0, 0.9


def _f1(v: float | None) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v:.1f}"


def _pct(v: float | None) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{100 * v:.0f} %"


class _Results:
    """The study's results by (hand, seed, rotation)."""

    def __init__(self, data: dict[str, Any]) -> None:
        self.by_key = {(r["hand"], r["seed"], float(r["rotation"])): r for r in data["results"]}
        self.hands, self.seeds = data["hands"], data["size"]["seeds"]
        self.rotations = [float(d) for d in data["size"]["rotations"]]

    def base(self, hand: str) -> dict[str, Any] | None:
        return self.by_key.get((hand, 0, 0.0))

    def seed_runs(self, hand: str) -> list[dict[str, Any]]:
        return [self.by_key[(hand, s, 0.0)] for s in range(self.seeds) if (hand, s, 0.0) in self.by_key]


def _spread(runs: list[dict[str, Any]]) -> float:
    return spread_mm(np.array([x["probe_mapped"] for x in runs]))


def _header(data: dict[str, Any]) -> list[str]:
    run, size, t, extras = data["run"], data["size"], data["training"], data["extras"]
    factors = ", ".join(f"{o['operator']} {o['size_factor']:.3f}" for o in data["operators"])
    v = run["versions"]
    return [
        "# The retargeter against issue 3's quality bar (held-out simulated operators)",
        "",
        f"Command: `{run['command']}`  ",
        f"Date: {run['date']}; code fingerprint {run['code_fingerprint']}; frame rule version {run['frame_rule']}; "
        f"machine: {run['machine']}; torch {v.get('torch')} on {run['threads']} thread(s), numpy {v.get('numpy')}; "
        f"1-minute load average {run['load_start']:.1f} / {run['load_end']:.1f} at the start / end (a shared "
        f"machine: times are upper bounds); this invocation {run['minutes']:.0f} min (a resumed run reuses its "
        "cache).  ",
        f"Data (`bench/protocol.py`): simulated operator 0, {size['train_frames']} training frames, its anchors and "
        f"{size['contact_poses']} contact poses; {size['held_out']} held-out operators x {size['eval_frames']} scored "
        f"frames and {size['pinch_frames']} pinch-set poses each; seeds 0-{size['seeds'] - 1}; perturbation "
        f"directions seed {run['direction_seed']}, eps 5 mm, {size['n_dirs']} directions.",
        "",
        f"Training: `TrainConfig` defaults at {t['steps']} steps with a {t['table']}-sample human-like table, hand "
        f"sizes {t['hand_scales']} (`TrainConfig.hand_scales`), input jitter {t['input_jitter']:g} of each finger's "
        f"half range; the contact classifier trained {t['contact_steps_per_step']} steps of {t['contact_batch']} per "
        f"mapper step on augmented batches (shift {t['contact_shift_mm']:.0f} mm, scale ±{t['contact_scale_pct']:.0f} "
        f"%), kept as the moving average of its weights (time constant {t['contact_average']:g}, decay "
        f"{t['contact_decay']:g} per step). Mapper level = mapped targets with the frame of the nearest robot sample; "
        "end to end = FK of the solved joints (with the contact refinement unless a column says otherwise); both are "
        "the benchmark's evaluation (`bench/evaluate.py`), averaged over the held-out operators. Each held-out hand is "
        f"scaled to the training hand's palm length (`protocol.size_matched`; factors {factors}); the size-match "
        f"section shows it off. Frame-to-frame figures and latencies use the first {extras['f2f_frames']} frames of "
        "each held-out operator's contiguous 120 Hz trajectory.",
        "",
        _rules(data),
        "",
    ]


def _rules(data: dict[str, Any]) -> str:
    bending = [f"{h} {f}" for h in data["hands"] for f in data["rules"][h]["bending_only"]]
    limited = [f"{h} {f}" for h in data["hands"] for f in data["rules"][h]["abduction_limited"]]
    return (
        f"Robot anchors: bending only on fingers without a lateral joint ({', '.join(bending) or 'none'}); "
        "finger abduction in the human-like table and the lateral anchors within the spec's `abduction_limit_deg` "
        f"of neutral, narrower than the URDF on {', '.join(limited) or 'no finger'} "
        "(`hands/samplers.human_like_limits`)."
    )


def _motion(res: _Results) -> list[str]:
    lines = [
        "## Motion consistency, seed 0 (bar: mapper LMC ≥ 90; end-to-end LMC above dex-retargeting)",
        "",
        "| hand | mapper GMC / LMC | end-to-end GMC / LMC | e2e LMC, refinement off (a pair scores > 0.5 on) | e2e LMC "
        "on-manifold dirs | zero responses e2e | mapped / robot extent mm (mean over fingers) | anchor error mm "
        "(thumb, mean) | dex-retargeting e2e GMC / LMC, same frames |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for hand in res.hands:
        r = res.base(hand)
        if r is None:
            lines.append(f"| {hand} | not run | | | | | | | |")
            continue
        off, peer = r["e2e_no_snap"], r["peer"]
        lines.append(
            f"| {hand} | {_f1(r['mapper']['gmc'])} / {_f1(r['mapper']['lmc'])} | {_f1(r['e2e']['gmc'])} / "
            f"{_f1(r['e2e']['lmc'])} | {_f1(off['lmc'])} ({_pct(off['firing'])} of frames) | "
            f"{_f1(r['on_manifold']['lmc'])} | {_pct(r['e2e']['zero_response'])} | "
            f"{np.mean(r['mapped_extent_mm']):.0f} / {np.mean(r['robot_extent_mm']):.0f} | "
            f"{r['anchor_error_mm'][0]:.1f}, {np.mean(r['anchor_error_mm']):.1f} | {_f1(peer['gmc'])} / "
            f"{_f1(peer['lmc'])} (n={peer['n']}) |"
        )
    lines += ["", *_verdicts(res), "", "Per-finger LMC (seed 0), thumb first:", ""]
    for hand in res.hands:
        r = res.base(hand)
        if r is not None:
            lines.append(
                f"- {hand}: mapper {[round(v, 1) for v in r['mapper']['per_finger_lmc']]}, end to end "
                f"{[round(v, 1) for v in r['e2e']['per_finger_lmc']]}"
            )
    return [*lines, ""]


def _verdicts(res: _Results) -> list[str]:
    """One line per bar of issue 3: which hands meet it, from the figures above (only what was run)."""
    base = {h: res.base(h) for h in res.hands if res.base(h) is not None}

    def line(name: str, passed: dict[str, bool]) -> str:
        if not passed:
            return f"- {name}: not measured in this run."
        ok = [h for h, v in passed.items() if v]
        return f"- {name}: met on {len(ok)} of {len(passed)} hands measured ({', '.join(ok) or 'none'})."

    def rot(level: str) -> dict[str, bool]:
        return {
            h: all(abs(res.by_key[(h, 0, d)][level]["lmc"] - r[level]["lmc"]) <= ROTATION_BAR for d in res.rotations)
            for h, r in base.items()
            if res.rotations and all((h, 0, d) in res.by_key for d in res.rotations)
        }

    # A spread over seeds needs at least two of them: with one, the seed bars are "not measured".
    seeds = {h: res.seed_runs(h) for h in base} if res.seeds > 1 else {}
    full = {h: runs for h, runs in seeds.items() if len(runs) == res.seeds}

    def stable(level: str) -> dict[str, bool]:
        return {h: float(np.std([x[level]["lmc"] for x in runs], ddof=1)) <= LMC_STD_BAR for h, runs in full.items()}

    angles = ", ".join(f"{d:+.0f}°" for d in res.rotations)
    return [
        "Bars (seed 0 unless stated):",
        "",
        line("mapper-level LMC ≥ 90", {h: r["mapper"]["lmc"] >= 90 for h, r in base.items()}),
        line(
            "end-to-end LMC above dex-retargeting's on the same frames",
            {h: r["e2e"]["lmc"] > r["peer"]["lmc"] for h, r in base.items()},
        ),  # fmt: skip
        line(
            "the same with the contact refinement off (dex-retargeting has no such step)",
            {h: r["e2e_no_snap"]["lmc"] > r["peer"]["lmc"] for h, r in base.items()},
        ),  # fmt: skip
        line(f"end-to-end LMC std ≤ {LMC_STD_BAR} over {res.seeds} seeds", stable("e2e")),
        line(f"mapper-level LMC std ≤ {LMC_STD_BAR} over {res.seeds} seeds", stable("mapper")),
        line(
            f"mapped-tip spread ≤ {SPREAD_BAR_MM:g} mm over {res.seeds} seeds",
            {h: _spread(runs) <= SPREAD_BAR_MM for h, runs in full.items()},
        ),  # fmt: skip
        line(f"end-to-end LMC within {ROTATION_BAR:g} points under every rotation ({angles})", rot("e2e")),
        line("mapper-level LMC within 2 points under every rotation", rot("mapper")),
        line(
            "pinch success ≥ 90 % with the classifier",
            {h: r["pinch"]["with"]["success"] >= PINCH_BAR for h, r in base.items()},
        ),  # fmt: skip
        line(
            "the same on the pairs the robot can close",
            {h: r["pinch"]["with"]["reachable_success"] >= PINCH_BAR for h, r in base.items()},
        ),  # fmt: skip
    ]


def _stability(res: _Results) -> list[str]:
    lines = [
        f"## Stability over seeds 0-{res.seeds - 1} (bar: LMC std ≤ {LMC_STD_BAR}, mapped-tip spread ≤ "
        f"{SPREAD_BAR_MM:g} mm; every std a sample std, ddof 1; spread: `bench.summary.spread_mm` of the mapped tips "
        "of fixed test frames)",
        "",
        "| hand | seeds done | mapper LMC mean ± std | e2e LMC mean ± std | mapped-tip spread mm |",
        "|---|---|---|---|---|",
    ]
    for hand in res.hands:
        runs = res.seed_runs(hand)
        if len(runs) < 2:
            lines.append(f"| {hand} | {len(runs)} | – | – | – |")
            continue
        m, e = np.array([x["mapper"]["lmc"] for x in runs]), np.array([x["e2e"]["lmc"] for x in runs])
        lines.append(
            f"| {hand} | {len(runs)} | {m.mean():.1f} ± {m.std(ddof=1):.2f} | {e.mean():.1f} ± {e.std(ddof=1):.2f} | "
            f"{_spread(runs):.2f} |"
        )
    return [*lines, ""]


def _rotations(res: _Results) -> list[str]:
    lines = [
        f"## Rotation about y of training and test data (bar: LMC within {ROTATION_BAR:g} points of the unrotated one)",
        "",
    ]
    if not res.rotations:
        return [*lines, "Not run.", ""]
    lines += [
        "| hand | " + " | ".join(f"{d:+.0f}° mapper / e2e LMC (Δ e2e)" for d in res.rotations) + " |",
        "|---|" + "---|" * len(res.rotations),
    ]
    for hand in res.hands:
        base, cells = res.base(hand), []
        for d in res.rotations:
            r = res.by_key.get((hand, 0, d))
            cells.append(
                "not run"
                if r is None or base is None
                else f"{_f1(r['mapper']['lmc'])} / {_f1(r['e2e']['lmc'])} ({r['e2e']['lmc'] - base['e2e']['lmc']:+.1f})"
            )
        lines.append(f"| {hand} | " + " | ".join(cells) + " |")
    return [*lines, ""]


def _pinch(res: _Results) -> list[str]:
    lines = [
        "## Pinch on the held-out pinch sets, through the glove (bar: ≥ 90 % with the classifier, clearly lower "
        "without)",
        "",
        "Success over every pinching pair (true thumb-finger gap < 1.5 cm), per pair (thumb-index first), and over "
        "the pairs this robot can close at all (its pinch templates reach < 1 cm; the others are a limit of the "
        "hand, not of the retargeter). False alarms: motion frames where the classifier fires although no pair is "
        "within 1.5 cm / every pair is beyond 3 cm.",
        "",
        "| hand | pinching pairs | glove-measured gap median mm | success with classifier | per pair | on the pairs "
        "the robot can close | without the classifier | robot gap median mm with / without | false alarms: no pair < "
        "1.5 cm / all > 3 cm |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for hand in res.hands:
        p = (res.base(hand) or {}).get("pinch")
        if p:
            closable = [
                f"{100 * v:.0f}" + ("" if ok else " (cannot close)")
                for v, ok in zip(p["with"]["per_pair"], p["reachable_pairs"])
            ]
            lines.append(
                f"| {hand} | {p['with']['n']} | {_f1(p['glove_gap_median_mm'])} | {_pct(p['with']['success'])} | "
                f"{', '.join(closable)} | {_pct(p['with']['reachable_success'])} | {_pct(p['without']['success'])} | "
                f"{_f1(p['with']['median_mm'])} / {_f1(p['without']['median_mm'])} | {_pct(p['false_alarm'])} / "
                f"{_pct(p['false_alarm_far'])} |"
            )
    return [*lines, ""]


def _solvers(res: _Results, data: dict[str, Any]) -> list[str]:
    lines = [
        "## Solver variants (seed 0): blend of the nearest samples, nearest sample, continuity, reach samples",
        "",
        "End-to-end LMC (perturbation protocol) with and without the contact refinement and its zero responses, the "
        "median distance of the solved fingertip to its mapped target (refinement off), pinch success with the "
        "classifier, and "
        f"on the first {data['extras']['f2f_frames']} frames of each held-out trajectory (stateful `retarget`) "
        "frame-to-frame LMC, joint jumps and the median thread time per frame (batch 1, one thread; the machine's "
        "other jobs inflate it: docs/bench-latency.md times the default against the nearest sample on a quiet core).",
        "",
        "| hand | solver | e2e LMC (refinement off) | zero responses | target error mm | pinch success "
        "| frame-to-frame LMC | f2f zero responses | joint jump median / p99 rad | µs per frame |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for hand in res.hands:
        for name, c in (res.base(hand) or {}).get("solvers", {}).items():
            lines.append(
                f"| {hand} | {name} | {_f1(c['lmc'])} ({_f1(c['lmc_no_snap'])}) | {_pct(c['zero'])} | "
                f"{c['target_error_mm']:.2f} | {_pct(c['pinch'])} | {_f1(c['f2f_lmc'])} | {_pct(c['f2f_zero'])} | "
                f"{c['jump_median_rad']:.3f} / {c['jump_p99_rad']:.3f} | {c['latency_us']:.0f} |"
            )
    return [*lines, ""]


def _size_match(res: _Results) -> list[str]:
    lines = [
        "## The operator size match (seed 0)",
        "",
        "LMC on the same held-out frames with each operator's hand as the glove measured it, without scaling it to "
        "the training hand's palm length (`human/hand_size.py`).",
        "",
        "| hand | mapper LMC with / without | end-to-end LMC with / without |",
        "|---|---|---|",
    ]
    for hand in res.hands:
        r = res.base(hand)
        if r is not None:
            off = r["without_size_match"]
            lines.append(
                f"| {hand} | {_f1(r['mapper']['lmc'])} / {_f1(off['mapper'])} | {_f1(r['e2e']['lmc'])} / "
                f"{_f1(off['e2e'])} |"
            )
    return [*lines, ""]


def _ik(res: _Results, data: dict[str, Any]) -> list[str]:
    lines = [
        "## Optional damped IK on top of the solver's answer (seed 0; off by default)",
        "",
        "`SolverConfig.ik_iters` damped least-squares steps per finger towards the mapped target (finite-difference "
        "Jacobian of the hand model). Target error: median distance of the solved fingertip to its mapped target; "
        "latency: median thread time of `Retargeter.retarget` (batch 1, one thread) on the first "
        f"{data['extras']['ik_latency_frames']} trajectory frames (0 steps: the default solver's row above).",
        "",
        "| hand | IK steps | e2e LMC | e2e LMC, refinement off | zero responses | target error mm | latency µs |",
        "|---|---|---|---|---|---|---|",
    ]
    for hand in res.hands:
        for iters, c in (res.base(hand) or {}).get("ik", {}).items():
            lines.append(
                f"| {hand} | {iters} | {_f1(c['lmc'])} | {_f1(c['lmc_no_snap'])} | {_pct(c['zero'])} | "
                f"{c['target_error_mm']:.2f} | {c['latency_us']:.0f} |"
            )
    return [*lines, ""]


def render(data: dict[str, Any]) -> str:
    """The page, from the JSON `retargeter_study.main` writes (nothing else)."""
    res = _Results(data)
    lines = _header(data) + _motion(res) + _stability(res) + _rotations(res) + _pinch(res)
    lines += _solvers(res, data) + _size_match(res) + _ik(res, data)
    return "\n".join(lines)
