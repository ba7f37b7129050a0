"""`anydexrt retarget`: joint commands for a whole recording, frame by frame as the runtime would."""

from __future__ import annotations

import argparse

from lerobot_anydexrt.cli._common import add_artifact_arguments


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "retarget",
        help="retarget a human recording offline to robot joints",
        description="Run the artifact DIR over every frame of FILE in order (stateful, as in teleoperation) and "
        "write OUT (.npz): q (N, D), joint_names (D,), robot fingertips (N, F, 3).",
    )
    add_artifact_arguments(p, "human data to retarget")
    p.add_argument("--out", required=True, metavar="FILE", help="output .npz file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    import numpy as np
    from tqdm.auto import tqdm

    from lerobot_anydexrt.cli._common import load_artifact_for
    from lerobot_anydexrt.errors import AnyDexRTError

    retargeter, human = load_artifact_for(args)
    q = np.stack([retargeter.retarget(frame) for frame in tqdm(human.fingertips, desc="retarget", unit="frame")])
    out = Path(args.out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        with out.open("wb") as f:
            np.savez(f, q=q, joint_names=np.array(retargeter.joint_names), tips=retargeter.hand.fingertips(q))
    except OSError as exc:
        raise AnyDexRTError(f"Cannot write {out}: {exc.strerror or exc}.") from None
    print(f"retargeted {len(q)} frames to {out}")
    return 0
