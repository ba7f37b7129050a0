"""What `AnyDexRTManus.calibrate()` runs: pick the glove source and the prompter, then the guided flow.

- `--teleop.glove=sim`: the simulated operator wearing the `sim` backend's glove session for that seed
  and preset (`PosingGlove`, with that glove's errors) answers every prompt, headless, on a virtual clock;
- `--teleop.glove=live`: the teleoperator's live glove and an interactive terminal;
- `--teleop.glove=replay` plays a fixed recording, which cannot follow prompts: refused with a message.

The result lands where the teleoperator looks for it (`{calibration_dir}/{id}.anydexrt/<hand>/`).
"""

from __future__ import annotations

import datetime
import time
from pathlib import Path
from typing import Any

from lerobot_anydexrt.calibration import store
from lerobot_anydexrt.calibration.flow import run_calibration
from lerobot_anydexrt.calibration.prompter import TerminalPrompter
from lerobot_anydexrt.calibration.settings import CalibrationSettings
from lerobot_anydexrt.calibration.sim import PosingGlove, SimPrompter, VirtualClock
from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove import make_glove
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.sim import sim_glove_session


def calibrate_from_lerobot(teleop: Any) -> Path:
    """`calibrate_teleoperator` for LeRobot's scripts: a failure ends the script with one sentence, no traceback.

    lerobot-calibrate does not catch errors itself (it only disconnects the device), so bad input, an
    abort or Ctrl-C become `SystemExit` with the message; the previous calibration is untouched either way.
    """
    try:
        return calibrate_teleoperator(teleop)
    except AnyDexRTError as exc:
        raise SystemExit(f"calibration not saved: {exc}") from None
    except KeyboardInterrupt:
        raise SystemExit("calibration interrupted; the previous calibration, if any, is unchanged.") from None


def calibrate_teleoperator(teleop: Any) -> Path:
    """Run the guided calibration for an `AnyDexRTManus` and store it under its calibration directory."""
    config = teleop.config
    settings: CalibrationSettings = getattr(config, "calibration", None) or CalibrationSettings()
    folder = store.calibration_folder(teleop.calibration_dir, teleop.id)
    meta = {
        "teleop_id": teleop.id,
        "glove": config.glove,
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    if config.glove == "sim":
        clock = VirtualClock()
        glove = PosingGlove(
            sim_glove_session(config.glove_preset, config.seed), config.glove_rate, clock, seed=config.seed
        )
        glove.start()
        prompter = SimPrompter(glove, clock, seed=config.seed)
        meta["operator"] = {
            "sim_glove_seed": config.seed,
            "glove_preset": config.glove_preset,
            "hand_scale": round(glove.operator.scale, 4),
        }
        return run_calibration(
            glove,
            prompter,
            teleop.hand,
            config.hand_name,
            folder,
            settings,
            clock,
            clock.sleep,
            meta,
            render_targets=False,
        )
    if config.glove == "replay":
        raise store.CalibrationError(
            "A replayed recording cannot follow calibration prompts; calibrate with --teleop.glove=live (or sim), "
            "or train from a recording with `anydexrt train --human FILE`."
        )

    glove = teleop.glove
    own = glove is None
    if own:
        glove = make_glove(config, teleop.faults, time.monotonic)
        glove.start()
    try:
        return run_calibration(
            glove, TerminalPrompter(), teleop.hand, config.hand_name, folder, settings, time.monotonic, time.sleep, meta
        )
    finally:
        if own:
            glove.stop()
