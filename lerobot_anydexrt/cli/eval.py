"""`anydexrt eval`: motion consistency (end to end and mapper level), coverage, pinch and latency of an artifact."""

from __future__ import annotations

import argparse
import json

from lerobot_anydexrt.cli._common import add_artifact_arguments


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "eval",
        help="score a trained retargeter on human data",
        description="Load the artifact DIR and score it on the human fingertips in FILE: GMC / LMC end to end and "
        "at mapper level, per finger, coverage, pinch success and per-frame latency.",
    )
    add_artifact_arguments(p, "human data to score on (held-out frames or another operator)")
    p.add_argument("--n", type=int, default=500, help="frames sampled for the perturbation metrics (default 500)")
    p.add_argument(
        "--seed", type=int, default=0, help="seed of the frame sample and perturbation directions (default 0)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from lerobot_anydexrt.cli._common import load_artifact_for
    from lerobot_anydexrt.errors import AnyDexRTError
    from lerobot_anydexrt.retarget.evaluation import evaluate

    if args.n < 1:
        raise AnyDexRTError(f"--n must be a positive number of frames, got {args.n}.")
    retargeter, human = load_artifact_for(args)
    result = evaluate(retargeter, human, n=args.n, seed=args.seed)
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"{result['hand']}: {result['n_frames']} frames")
    print(f"  end to end   GMC {result['gmc']:.1f}  LMC {result['lmc']:.1f}")
    print(f"  mapper level GMC {result['mapper']['gmc']:.1f}  LMC {result['mapper']['lmc']:.1f}")
    print(
        f"  coverage {100 * result['coverage']:.1f} %   pinch success {100 * result['pinch']['success_rate']:.1f} % "
        f"of {result['pinch']['n']}"
    )
    print(f"  latency median {result['latency_us']['median']:.0f} us, p95 {result['latency_us']['p95']:.0f} us")
    return 0
