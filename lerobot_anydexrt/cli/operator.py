"""`anydexrt operator`: write simulated human data (an operator measured by a simulated glove)."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    from lerobot_anydexrt.human.glove import DEFAULT_PRESET, PRESETS
    from lerobot_anydexrt.human.recording import DEFAULT_SAMPLER, SAMPLERS

    parser = subparsers.add_parser(
        "operator",
        help="write simulated human data (fingertips, keypoints, frames) for one operator",
        description=(
            "Simulate operator K moving their hand while a simulated glove measures it, and write an .npz "
            "with fingertips (N, 5, 3), keypoints (N, 21, 3, MediaPipe order), frames (N, 5, 3, 3), true "
            "pinch labels (N, 4) and the true fingertips, in metres in the operator wrist frame "
            "(x palmar, y toward the thumb, z toward the middle finger). `load_human` reads it."
        ),
    )
    parser.add_argument("--out", required=True, metavar="FILE.npz", help="output file (.npz)")
    parser.add_argument("--n", type=int, default=20_000, help="number of samples (default %(default)s)")
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of the recording: poses and glove errors (default %(default)s)"
    )
    parser.add_argument(
        "--operator",
        type=int,
        default=0,
        metavar="K",
        help="which simulated person; the same K is the same hand in every recording (default %(default)s)",
    )
    parser.add_argument(
        "--population",
        type=int,
        default=0,
        metavar="SEED",
        help="seed of the operator population K is drawn from (default %(default)s)",
    )
    parser.add_argument(
        "--glove",
        default=DEFAULT_PRESET,
        choices=sorted(PRESETS),
        help="glove error preset; ideal gives the true pose (default %(default)s)",
    )
    parser.add_argument(
        "--sampler",
        default=DEFAULT_SAMPLER,
        choices=SAMPLERS,
        help="how the operator moves: a continuous recording, independent synergy, "
        "exploration or uniform poses, the labelled pinch set, or held moving pinches (default %(default)s)",
    )
    parser.add_argument(
        "--rate",
        type=float,
        default=None,
        metavar="HZ",
        help="glove rate of a trajectory (default: the glove preset's, 120 Hz for manus)",
    )
    parser.add_argument(
        "--rotate-y",
        type=float,
        default=0.0,
        metavar="DEG",
        help="rotate the measured data and anchors about the wrist y axis, as a misaligned glove would (default "
        "%(default)s)",
    )
    parser.add_argument(
        "--anchors",
        default=None,
        metavar="FILE.npz",
        help="also write this operator's anchors (lateral and bending, K0 = 5 per digit), measured by the same glove",
    )
    parser.add_argument(
        "--side",
        default="right",
        choices=("right", "left"),
        help="which hand the operator wears the glove on; a left hand's data are its mirror image in y, thumb "
        "toward -y, and `anydexrt train` mirrors them into the right-hand convention (default %(default)s)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np
    from scipy.spatial.transform import Rotation

    from lerobot_anydexrt.errors import AnyDexRTError
    from lerobot_anydexrt.human.anchors import human_anchors, save_anchors
    from lerobot_anydexrt.human.data import save_human
    from lerobot_anydexrt.human.glove import SimulatedGlove
    from lerobot_anydexrt.human.operator import SimulatedOperator
    from lerobot_anydexrt.human.recording import record
    from lerobot_anydexrt.sides import mirrored, mirrored_anchors

    if args.operator < 0:
        raise AnyDexRTError(f"--operator must be 0 or more, got {args.operator}.")
    for option, value in (("--out", args.out), ("--anchors", args.anchors)):
        if value is not None and not value.endswith(".npz"):
            raise AnyDexRTError(f"{option} {value} must name a .npz file; add the .npz extension.")
    op = SimulatedOperator.create(args.operator, args.population)
    reading = record(
        op,
        args.n,
        sampler=args.sampler,
        seed=args.seed,
        glove=args.glove,
        rate_hz=args.rate,
        rotate_y_deg=args.rotate_y,
        progress=None,
    )
    measured = reading.measured if args.side == "right" else mirrored(reading.measured)
    path = save_human(args.out, measured)
    print(
        f"wrote {len(reading.measured)} samples of operator {op.index} (hand scale {op.scale:.3f}, "
        f"glove {args.glove}, sampler {args.sampler}, {args.side} hand) to {path}"
    )
    if args.anchors:
        glove = SimulatedGlove(op, args.glove, seed=args.seed)
        anchors = human_anchors(
            op, np.random.default_rng([args.seed, op.index, op.population_seed, 1]), glove.keypoints
        )
        if args.rotate_y:
            anchors = anchors.rotated(Rotation.from_euler("y", args.rotate_y, degrees=True))
        anchors = anchors if args.side == "right" else mirrored_anchors(anchors)
        print(f"wrote anchors to {save_anchors(args.anchors, anchors)}")
    return 0
