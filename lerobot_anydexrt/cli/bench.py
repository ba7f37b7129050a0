"""`anydexrt bench`: the paper's simulation study on this project's code, against GeoRT and dex-retargeting.

Runs every task (cached per hand / method / variant / seed, so an interrupted run resumes), then writes
`benchmarks.md`, `benchmarks.json` and `figures/bench-*.png` under `--out`. `--quick` is the same
study at a size that fits ~10 minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import shlex

from lerobot_anydexrt.cli._common import DEVICES, check_device


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "bench",
        help="benchmark AnyDexRT against GeoRT and dex-retargeting (Table 1-3, calibration, stability, pinch)",
        description="Train and evaluate every method on every hand on held-out simulated operators and write "
        "benchmarks.md (tables, figures, command, machine, versions) and benchmarks.json to OUT. Results are cached "
        "per task, so re-running the same command resumes an interrupted run.",
    )
    p.add_argument(
        "--quick", action="store_true", help="fewer seeds, samples and steps (same code path; ~10 min on 2 cores)"
    )
    p.add_argument("--hands", nargs="+", metavar="HAND", help="hands to benchmark (default: every built-in hand)")
    p.add_argument(
        "--methods", nargs="+", metavar="METHOD", help="methods (default: anydexrt geort optimization-vector dexpilot)"
    )
    p.add_argument(
        "--seeds", type=int, metavar="N", help="training seeds of the stochastic methods (default 5, --quick 2)"
    )
    p.add_argument(
        "--real-data", metavar="FILE", help="a real human recording for the real-data check (e.g. a MediaPipe .npz)"
    )
    p.add_argument(
        "--out",
        default="docs",
        metavar="DIR",
        help="where benchmarks.md, benchmarks.json and figures/ go (default docs)",
    )
    p.add_argument("--hand-dir", metavar="DIR", help="folder holding the hands' URDFs (default: $ANYDEXRT_HAND_DIR)")
    p.add_argument(
        "--cache",
        metavar="DIR",
        help="per-task result cache (default: ANYDEXRT_CACHE_DIR/bench/<size>); delete it after changing the code",
    )
    p.add_argument(
        "--device",
        choices=DEVICES,
        default="cpu",
        help="where AnyDexRT and GeoRT train: cpu (default) or cuda; evaluation and timing stay on the CPU",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help="tasks run at once, in N processes sharing the CPU threads (default 1)",
    )
    p.add_argument(
        "--stop-after",
        type=float,
        metavar="MIN",
        help="start no task after MIN minutes and write the page from the tasks done (marked partial); the same "
        "command resumes",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from lerobot_anydexrt.bench.methods import METHODS, method
    from lerobot_anydexrt.bench.sizes import FULL, QUICK
    from lerobot_anydexrt.bench.study import run_study
    from lerobot_anydexrt.errors import AnyDexRTError
    from lerobot_anydexrt.hands import builtin_hands
    from lerobot_anydexrt.provenance import code_fingerprint
    from lerobot_anydexrt.settings import cache_dir, set_hand_asset_dir

    if args.hand_dir:
        set_hand_asset_dir(args.hand_dir)
    size = QUICK if args.quick else FULL
    if args.seeds is not None:
        if args.seeds < 1:
            raise AnyDexRTError(f"--seeds must be at least 1, got {args.seeds}.")
        size = size.with_seeds(args.seeds)
    hands = list(args.hands or builtin_hands("right"))
    unknown = [h for h in hands if h not in builtin_hands()]
    if unknown:
        raise AnyDexRTError(f"Unknown hand(s) {', '.join(unknown)}; choose from {', '.join(builtin_hands())}.")
    methods = [method(m).name for m in (args.methods or METHODS)]
    if args.real_data is not None and not Path(args.real_data).is_file():
        raise AnyDexRTError(f"--real-data {args.real_data} is not a file; give a recording or leave the option out.")
    if args.jobs < 1:
        raise AnyDexRTError(f"--jobs must be at least 1, got {args.jobs}.")
    if args.stop_after is not None and not args.stop_after > 0:
        raise AnyDexRTError(f"--stop-after is a positive number of minutes, got {args.stop_after}.")
    check_device(args.device)
    device = args.device
    # Results trained on a GPU differ in rounding from CPU ones: each device keeps its own cache.
    suffix = "" if device == "cpu" else f"-{device}"
    cache = (
        Path(args.cache)
        if args.cache
        else cache_dir() / "bench" / f"{size.name}-{size.fingerprint()}-{code_fingerprint()}{suffix}"
    )
    command = shlex.join(["anydexrt", "bench", *_argv(args)])
    stop_after_s = None if args.stop_after is None else 60.0 * args.stop_after
    study = run_study(
        size,
        hands,
        methods,
        Path(args.out),
        cache,
        command,
        args.real_data,
        progress=not args.no_progress,
        device=device,
        jobs=args.jobs,
        stop_after_s=stop_after_s,
    )
    page, summary, failed = study.page, study.summary, study.failed
    done = f"{len(study.results)} tasks" + (
        f" of {study.planned}: partial, rerun to resume" if len(study.results) < study.planned else ""
    )
    print(f"wrote {page} ({done}, {len(failed)} failed; cache {cache})")
    for check in summary["ordering"]:
        verdict = (
            "DOES NOT HOLD"
            if check["fails_on"]
            else "not measured yet"
            if not check["measured"]
            else "holds where measured"
            if check["not_measured"]
            else "holds"
        )
        print(f"  {verdict}: {check['claim']}")
    return 1 if failed else 0


def _argv(args: argparse.Namespace) -> list[str]:
    """The options that decide this run's results, as the command line the page states."""
    out = ["--quick"] if args.quick else []
    for flag, value in (("--hands", args.hands), ("--methods", args.methods)):
        if value:
            out += [flag, *value]
    if args.device != "cpu":
        out += ["--device", args.device]
    for flag, value in (
        ("--seeds", args.seeds),
        ("--jobs", args.jobs if args.jobs > 1 else None),
        ("--hand-dir", args.hand_dir),
        ("--real-data", args.real_data),
        ("--out", args.out),
    ):
        if value is not None:
            out += [flag, str(value)]
    return out
