"""Robot hand models: a YAML spec plus a URDF give batched fingertip kinematics, joint roles and samples.

`load_hand("wuji")` loads a built-in hand (specs in `specs/`, URDFs under the hand-asset directory);
`load_hand("path/to/myhand.yaml")` loads a user's own hand from its spec.
"""

from __future__ import annotations

from pathlib import Path

from lerobot_anydexrt.errors import HandSpecError
from lerobot_anydexrt.hands.model import HandModel
from lerobot_anydexrt.hands.spec import FingerSpec, HandSpec

SPEC_DIR = Path(__file__).parent / "specs"

__all__ = ["FingerSpec", "HandModel", "HandSpec", "builtin_hands", "check_hand_choice", "load_hand", "load_spec"]


def builtin_hands() -> tuple[str, ...]:
    """Names of the hands with a spec shipped in this package."""
    return tuple(sorted(p.stem for p in SPEC_DIR.glob("*.yaml")))


def check_hand_choice(value: str | Path, flag: str) -> None:
    """Raise unless `value` names a built-in hand or an existing spec file (a config check; loads nothing)."""
    if str(value) in builtin_hands() or Path(value).expanduser().is_file():
        return
    raise HandSpecError(
        f"{flag}={str(value)!r} is neither a built-in hand ({', '.join(builtin_hands())}) nor a hand spec file; "
        "pick one of those or give the path of your spec YAML."
    )


def load_spec(name_or_spec_path: str | Path) -> HandSpec:
    """The spec of a built-in hand name or of a spec YAML file."""
    if isinstance(name_or_spec_path, str) and name_or_spec_path in builtin_hands():
        return HandSpec.from_yaml(SPEC_DIR / f"{name_or_spec_path}.yaml")
    path = Path(name_or_spec_path).expanduser()
    if path.is_file() or path.suffix in (".yaml", ".yml") or len(path.parts) > 1:
        return HandSpec.from_yaml(path)
    raise HandSpecError(
        f"unknown hand '{name_or_spec_path}'; use a built-in hand ({', '.join(builtin_hands())}) or a path to a spec "
        "YAML file."
    )


def load_hand(name_or_spec_path: str | Path | HandSpec) -> HandModel:
    """The hand model of a built-in hand name, a spec YAML file or a `HandSpec`."""
    spec = name_or_spec_path if isinstance(name_or_spec_path, HandSpec) else load_spec(name_or_spec_path)
    return HandModel(spec)
