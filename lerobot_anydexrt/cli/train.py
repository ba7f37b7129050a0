"""`anydexrt train`: learn a retargeter for one hand from human fingertip data and save it as an artifact."""

from __future__ import annotations

import argparse
import sys

from lerobot_anydexrt.cli._common import DEVICES, check_device, load_inputs


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "train",
        help="train a retargeter (fingertip mapper, contact classifier, solver tables) for one hand",
        description="Train AnyDexRT's fingertip mapper and contact classifier for HAND on the human fingertips "
        "in FILE, build the solver's tables and pinch templates, and write the artifact directory OUT.",
    )
    p.add_argument("--hand", required=True, help="built-in hand name (see `anydexrt hands`) or a hand spec YAML file")
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument(
        "--human",
        metavar="FILE",
        help="human data (.npz from `anydexrt operator`, a (N, 21, 3) .npy of keypoints, ...)",
    )
    source.add_argument(
        "--from-calibration",
        metavar="NAME",
        help="re-train from the samples, anchors and contact captures of a lerobot-calibrate calibration (a teleop id "
        "or its folder); the artifact is stored in that calibration for HAND unless --out is given",
    )
    p.add_argument(
        "--anchors",
        metavar="FILE",
        help="recorded anchor poses of the operator; without it the built-in simulated operator's anchors, "
        "scaled to the human data, are used (with a warning)",
    )
    p.add_argument("--seed", type=int, default=0, help="training seed (default 0); a seed gives identical weights")
    length = p.add_mutually_exclusive_group()
    length.add_argument("--epochs", type=int, help="epochs of resampled human points per finger (default 20)")
    length.add_argument(
        "--steps", type=int, help="total optimizer steps instead of epochs (split into at most 20 equal epochs)"
    )
    p.add_argument(
        "--ablate",
        nargs="+",
        default=[],
        metavar="TERM",
        help="loss terms to switch off: chamfer, distance, motion, anchor",
    )
    p.add_argument("--full-chamfer", action="store_true", help="GeoRT-style two-way Chamfer instead of the partial one")
    p.add_argument(
        "--rotate-y",
        type=float,
        default=0.0,
        metavar="DEG",
        help="rotate the human data about y by DEG degrees first (a misaligned glove)",
    )
    p.add_argument("--device", choices=DEVICES, default="cpu", help="where to train (default cpu)")
    p.add_argument(
        "--table-size",
        type=int,
        metavar="N",
        help="robot samples in the solver and frame look-up table (default 100000; smaller trains faster, less "
        "precisely)",
    )
    p.add_argument("--out", metavar="DIR", help="artifact directory to write (required with --human)")
    p.set_defaults(func=run)


def _config(args: argparse.Namespace):
    from lerobot_anydexrt.errors import AnyDexRTError
    from lerobot_anydexrt.retarget.training import TrainConfig

    base = TrainConfig()
    length = {"epochs": args.epochs} if args.epochs is not None else {}
    if args.steps is not None:
        if args.steps < 1:
            raise AnyDexRTError(f"--steps must be a positive number of optimizer steps, got {args.steps}.")
        # Exactly --steps steps, in as many equal epochs (at most the default count) as divide them.
        epochs = max(e for e in range(1, min(base.epochs, args.steps) + 1) if args.steps % e == 0)
        length = {"epochs": epochs, "points_per_epoch": args.steps // epochs * base.batch_size}
    table = {"robot_table_size": args.table_size} if args.table_size is not None else {}
    return TrainConfig(
        seed=args.seed, ablate=tuple(args.ablate), full_chamfer=args.full_chamfer, device=args.device, **length, **table
    )


def run(args: argparse.Namespace) -> int:
    check_device(args.device)
    if args.from_calibration:
        from lerobot_anydexrt.calibration.retrain import retrain_calibration

        out = retrain_calibration(args.from_calibration, args.hand, _config(args), out=args.out)
        print(f"trained {args.hand} from calibration {args.from_calibration}; artifact: {out}")
        return 0
    if args.out is None:
        from lerobot_anydexrt.errors import AnyDexRTError

        raise AnyDexRTError("--out DIR is needed with --human: say where to write the artifact.")

    from scipy.spatial.transform import Rotation

    from lerobot_anydexrt.human.anchors import load_anchors
    from lerobot_anydexrt.retarget import Retargeter
    from lerobot_anydexrt.retarget.simulated_guidance import approximate_human_anchors
    from lerobot_anydexrt.retarget.training import train
    from lerobot_anydexrt.sides import anchors_to_shared_convention

    config = _config(args)
    hand, human = load_inputs(args.hand, args.human, args.rotate_y)
    if args.anchors:
        anchors = anchors_to_shared_convention(load_anchors(args.anchors))
        if args.rotate_y:  # recorded through the same misaligned glove as the human data
            anchors = anchors.rotated(Rotation.from_euler("y", args.rotate_y, degrees=True))
    elif "anchor" in config.ablate:
        anchors = None
    else:
        print(
            "warning: no --anchors given; using the simulated operator's anchors scaled to the human data",
            file=sys.stderr,
        )
        anchors = approximate_human_anchors(human, seed=args.seed)
    trained = train(hand, human, anchors, config)
    out = Retargeter.from_trained(trained, hand).save(args.out)
    last = trained.history[-1] if trained.history else {}
    print(
        f"trained {hand.name} in {trained.train_seconds:.1f} s (final loss {last.get('total', float('nan')):.4g}); "
        f"artifact: {out}"
    )
    return 0
