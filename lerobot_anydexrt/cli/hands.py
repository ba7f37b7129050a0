"""`anydexrt hands`: list the built-in robot hands; `anydexrt hands check SPEC`: verify a hand spec."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "hands",
        help="list built-in robot hands, or check a hand spec",
        description="Without a subcommand: list the built-in robot hands with their DoF and fingers.",
    )
    parser.add_argument(
        "--hand-dir",
        metavar="DIR",
        help="hand-asset directory holding <hand>/<hand>_right_kinematics.urdf (default: $ANYDEXRT_HAND_DIR)",
    )
    parser.set_defaults(func=_list)
    sub = parser.add_subparsers(dest="hands_command", metavar="SUBCOMMAND")
    check = sub.add_parser(
        "check",
        help="verify hand specs: files, links, frame convention",
        description=(
            "Load each hand spec (built-in name or YAML file) and verify that its URDF and links exist, that the "
            "fingertips point toward +z at the neutral pose, the index lies at larger y than the last finger, the "
            "thumb on the +y side, and the fingers curl toward +x (palm normal). Prints what it found; exits 1 if a "
            "check fails."
        ),
    )
    check.add_argument(
        "specs", nargs="+", metavar="SPEC_OR_NAME", help="built-in hand name or path to a hand spec YAML file"
    )
    check.add_argument(
        "--hand-dir",
        metavar="DIR",
        default=argparse.SUPPRESS,
        help="hand-asset directory holding <hand>/<hand>_right_kinematics.urdf (default: $ANYDEXRT_HAND_DIR)",
    )
    check.set_defaults(func=_check)


def _use_hand_dir(args: argparse.Namespace) -> None:
    from lerobot_anydexrt import settings

    if getattr(args, "hand_dir", None):
        settings.set_hand_asset_dir(args.hand_dir)


def _list(args: argparse.Namespace) -> int:
    from lerobot_anydexrt.errors import HandSpecError
    from lerobot_anydexrt.hands import builtin_hands, load_hand, load_spec

    _use_hand_dir(args)
    rows, problems = [], []
    for name in builtin_hands():
        spec = load_spec(name)
        try:
            dof = str(load_hand(spec).dof)
        except HandSpecError as exc:
            dof = "?"
            problems.append(f"{name}: {exc}")
        rows.append((name, dof, ", ".join(spec.finger_names)))
    width = max(len(r[0]) for r in rows)
    print(f"{'hand':<{width}}  DoF  fingers")
    for name, dof, fingers in rows:
        print(f"{name:<{width}}  {dof:>3}  {fingers}")
    for problem in problems:
        print(f"note: {problem}")
    return 0


def _check(args: argparse.Namespace) -> int:
    from lerobot_anydexrt.hands import load_hand
    from lerobot_anydexrt.hands.check import check_hand

    _use_hand_dir(args)
    reports = [check_hand(load_hand(spec)) for spec in args.specs]
    print("\n\n".join(r.format() for r in reports))
    return 0 if all(r.ok for r in reports) else 1
