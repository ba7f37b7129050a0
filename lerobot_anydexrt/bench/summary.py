"""From per-task results to the study's tables: seed means and stds, averages, and the published ordering.

Everything here is arithmetic on cached results (no method runs), so a report can be rebuilt at any time
from the cache. Seeds are summarised as mean and sample std (ddof 1; None for a single seed), hands are
averaged with equal weight, and the ordering checks restate the paper's claims as tests on these
numbers, each with the hands or angles where it fails.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lerobot_anydexrt.bench.cache import TaskKey
from lerobot_anydexrt.bench.hyperparameters import hyperparameters
from lerobot_anydexrt.bench.methods import METHODS
from lerobot_anydexrt.bench.runner import ABLATION, ABLATION_HAND, CALIBRATION_HAND, DEFAULT, REAL, rotation_variant
from lerobot_anydexrt.bench.sizes import BenchSize

Results = dict[TaskKey, dict[str, Any]]
# The paper's claims, with the baselines each is checked against.
LEARNED_PEER = "geort"
OPTIMIZATION_PEER = "optimization-vector"
FLAT_LMC_POINTS = 2.0  # "flat under rotations": within this many LMC points of the unrotated run
ORDER_OF_MAGNITUDE = 10.0
# Table 3 in the paper's order, the full method ("+ anchors") being the Table 1 run.
TABLE3_ROWS = (*list(ABLATION)[:3], DEFAULT, *list(ABLATION)[3:])


def _stat(values: list[float]) -> dict[str, Any]:
    v = np.asarray([x for x in values if x is not None and np.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"mean": None, "std": None, "n": 0}
    return {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if v.size > 1 else None, "n": int(v.size)}


def _get(result: dict[str, Any], path: str) -> float | None:
    value: Any = result
    for part in path.split("."):
        if not isinstance(value, dict) or part not in value:
            return None
        value = value[part]
    return value


FIELDS = {
    "gmc": "end_to_end.gmc",
    "lmc": "end_to_end.lmc",
    "zero_response": "end_to_end.zero_response",
    "mapper_gmc": "mapper.gmc",
    "mapper_lmc": "mapper.lmc",
    "coverage": "coverage",
    "pinch_success": "pinch.success_rate",
    "pinch_median_mm": "pinch.median_distance_mm",
    "pinch_n": "pinch.n",
    "mapped_extent_mm": "mapped_extent_mm",
    "latency_median_us": "latency_us.median",
    "latency_p95_us": "latency_us.p95",
    "train_seconds": "fit.train_seconds",
}


def _seed_runs(results: Results, hand: str, method: str, variant: str) -> list[dict[str, Any]]:
    runs = [r for k, r in sorted(results.items()) if (k.hand, k.method, k.variant) == (hand, method, variant)]
    return [r for r in runs if "error" not in r]


def _errors(results: Results, hand: str, method: str, variant: str) -> list[str]:
    return sorted(
        {
            r["error"]
            for k, r in results.items()
            if (k.hand, k.method, k.variant) == (hand, method, variant) and "error" in r
        }
    )


def spread_mm(positions: np.ndarray) -> float:
    """The benchmarks' one spread over seeds: positions (S, ..., 3) in metres -> per point the norm of the
    per-axis sample std (ddof 1) over the S seeds, averaged over points, in mm."""
    return float(np.linalg.norm(np.std(np.asarray(positions), axis=0, ddof=1), axis=-1).mean() * 1000)


def stability_mm(runs: list[dict[str, Any]]) -> float | None:
    """`spread_mm` of the retargeted tips over the seeds' runs (None with fewer than two)."""
    positions = [np.asarray(r["positions"]) for r in runs if "positions" in r]
    if len(positions) < 2:
        return None
    return spread_mm(np.stack(positions))


def cell(results: Results, hand: str, method: str, variant: str = DEFAULT) -> dict[str, Any]:
    """Seed statistics of every field for one hand / method / variant."""
    runs = _seed_runs(results, hand, method, variant)
    out: dict[str, Any] = {name: _stat([_get(r, path) for r in runs]) for name, path in FIELDS.items()}
    out["seeds"] = len(runs)
    out["stability_mm"] = stability_mm(runs)
    out["scaling_factor"] = next(
        (r["fit"]["scaling_factor"] for r in runs if "scaling_factor" in r.get("fit", {})), None
    )
    if not runs:
        out["errors"] = _errors(results, hand, method, variant)
    return out


def _mean_of(cells: list[dict[str, Any]], name: str) -> float | None:
    values = [c[name]["mean"] if isinstance(c[name], dict) else c[name] for c in cells]
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values and len(values) == len(cells) else None


def summarise(results: Results, hands: list[str], methods: list[str], size: BenchSize) -> dict[str, Any]:
    """The study as plain data: Table 1 (+ coverage, pinch, stability), Table 2, Table 3, calibration, real data."""
    table1 = {h: {m: cell(results, h, m) for m in methods} for h in hands}
    average = {
        m: {name: _mean_of([table1[h][m] for h in hands], name) for name in (*FIELDS, "stability_mm")} for m in methods
    }
    speed_hand = ABLATION_HAND if ABLATION_HAND in hands else hands[0]
    table2 = {}
    for m in methods:
        c = table1[speed_hand][m]
        median, p95 = c["latency_median_us"]["mean"], c["latency_p95_us"]["mean"]
        per_hand = [table1[h][m]["latency_median_us"]["mean"] for h in hands]
        settings = hyperparameters(m)
        table2[m] = {
            "hyperparameters": list(settings),
            "n_hyperparameters": len(settings),
            "hand": speed_hand,
            "hz_median": None if median is None else 1e6 / median,
            "hz_p95": None if p95 is None else 1e6 / p95,
            "hz_median_all_hands": None if None in per_hand else float(np.median([1e6 / t for t in per_hand])),
        }
    table3 = (
        {v: cell(results, ABLATION_HAND, "anydexrt", v) for v in TABLE3_ROWS}
        if ABLATION_HAND in hands and "anydexrt" in methods
        else {}
    )
    calibration: dict[str, Any] = {}
    if CALIBRATION_HAND in hands:
        for axis in size.rotation_axes:
            calibration[axis] = {}
            for m in methods:
                unrotated = _seed_runs(results, CALIBRATION_HAND, m, DEFAULT)[:1]
                points = {0.0: unrotated[0] if unrotated else None}
                for d in size.rotations:
                    runs = _seed_runs(results, CALIBRATION_HAND, m, rotation_variant(axis, d))
                    points[d] = runs[0] if runs else None
                calibration[axis][m] = {
                    level: {str(d): (None if r is None else _get(r, f"{level}.lmc")) for d, r in sorted(points.items())}
                    for level in ("end_to_end", "mapper")
                }
    real_hands = sorted({k.hand for k in results if k.variant == REAL}, key=hands.index)
    real = {h: {m: cell(results, h, m, REAL) for m in methods} for h in real_hands}
    summary = {
        "table1": table1,
        "average": average,
        "table2": table2,
        "table3": table3,
        "calibration": calibration,
        "real": real,
    }
    summary["ordering"] = ordering(summary, hands, methods)
    return summary


def _lmc(c: dict[str, Any], level: str = "lmc") -> float | None:
    return c[level]["mean"]


def ordering(summary: dict[str, Any], hands: list[str], methods: list[str]) -> list[dict[str, Any]]:
    """The paper's claims as checks on these numbers: what was compared, whether it holds, where not."""
    checks: list[dict[str, Any]] = []
    if "anydexrt" not in methods:
        return checks
    t1 = summary["table1"]
    peers = [p for p in (LEARNED_PEER, OPTIMIZATION_PEER) if p in methods]
    for level, label in (
        ("lmc", "end to end"),
        ("mapper_lmc", "mapper level (a peer without a mapper: its end-to-end LMC)"),
    ):
        checks.append(
            _above_peers(t1, hands, peers, level, f"AnyDexRT's LMC above both baselines on every hand, {label}")
        )
    if summary["real"]:  # not a claim of the paper: the same comparison on the real recording
        real = summary["real"]
        checks.append(
            _above_peers(real, list(real), peers, "lmc", "The same on the real recording (real-data check), end to end")
        )
    if LEARNED_PEER in methods:
        failed, missing, ratios = [], [], {}
        for h in hands:
            ours, theirs = t1[h]["anydexrt"]["stability_mm"], t1[h][LEARNED_PEER]["stability_mm"]
            ratio = None if not ours or theirs is None else theirs / ours
            ratios[h] = ratio
            if ratio is None:
                missing.append(h)
            elif ratio < ORDER_OF_MAGNITUDE:
                failed.append(h)
        checks.append(
            _check(
                "AnyDexRT's seed spread of retargeted positions an order of magnitude below GeoRT's",
                failed,
                missing,
                len(hands),
            )
            | {"ratios": ratios}
        )
    for axis, per_method in summary["calibration"].items():
        drops = {}
        for m, levels in per_method.items():
            curve = levels["end_to_end"]
            base = curve.get("0.0")
            rotated = [v for d, v in curve.items() if d != "0.0" and v is not None]
            drops[m] = None if base is None or not rotated else float(base - min(rotated))
        ours = drops.get("anydexrt")
        missing = [METHODS[m].label for m, v in drops.items() if v is None]
        failed = ([] if ours is None or ours <= FLAT_LMC_POINTS else ["AnyDexRT not flat"]) + [
            METHODS[m].label for m, v in drops.items() if m != "anydexrt" and None not in (v, ours) and v <= ours
        ]
        claim = (
            f"AnyDexRT's end-to-end LMC flat (within {FLAT_LMC_POINTS:g} points) under rotations about {axis} "
            "while the baselines drop"
        )
        checks.append(_check(claim, failed, missing, len(drops)) | {"largest_drop": drops})
    t2 = summary["table2"]
    ours = t2["anydexrt"]["hz_median"]
    ratios = {
        p: (None if ours is None or t2[p]["hz_median"] is None else ours / t2[p]["hz_median"])
        for p in methods
        if p != "anydexrt"
    }
    failed = [METHODS[p].label for p, r in ratios.items() if r is not None and r <= 1]
    missing = [METHODS[p].label for p, r in ratios.items() if r is None]
    checks.append(
        _check("AnyDexRT's per-frame speed ahead of every baseline", failed, missing, len(ratios)) | {"ratios": ratios}
    )
    return checks


def _above_peers(table: dict[str, Any], hands: list[str], peers: list[str], level: str, claim: str) -> dict[str, Any]:
    """AnyDexRT's `level` LMC above each peer's on each hand of `table` (a peer without that level: its e2e LMC)."""
    failed, missing = [], []
    for h in hands:
        ours = _lmc(table[h]["anydexrt"], level)
        for p in peers:
            theirs = _lmc(table[h][p], level)
            theirs = _lmc(table[h][p], "lmc") if theirs is None else theirs
            pair = f"{h} vs {METHODS[p].label}"
            if ours is None or theirs is None:
                missing.append(pair)
            elif ours <= theirs:
                failed.append(pair)
    return _check(claim, failed, missing, len(hands) * len(peers))


def _check(claim: str, failed: list[str], missing: list[str], compared: int) -> dict[str, Any]:
    """One claim over `compared` comparisons: it holds when none fails and none is missing (a partial run
    leaves cells empty); `measured` is False when every one is missing."""
    return {
        "claim": claim,
        "holds": not failed and not missing,
        "fails_on": failed,
        "not_measured": missing,
        "measured": len(missing) < compared,
    }
