"""Glove sources: one interface (`GloveSource`), three backends (`sim`, `replay`, `live`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from lerobot_anydexrt.faults import FaultLog

from .base import Clock, GloveSource
from .frame import GloveFrame, frame_fault
from .sided import SidedGlove

if TYPE_CHECKING:
    from ..config_anydexrt_manus import AnyDexRTManusConfig

__all__ = ["Clock", "GloveFrame", "GloveSource", "frame_fault", "make_glove"]


def make_glove(config: AnyDexRTManusConfig, faults: FaultLog, clock: Clock) -> GloveSource:
    """The glove backend `config.glove` names, not yet started, its frames in the shared convention: a glove
    worn on the hand `config.side` (`sided.SidedGlove`), or a replay, which is already in the convention."""
    # Only the chosen backend is imported (start-up time: replay reads LeRobot datasets, sim the operator model).
    if config.glove == "sim":
        from .sim import SimGlove

        sim = SimGlove(
            rate=config.glove_rate, seed=config.seed, clock=clock, preset=config.glove_preset, side=config.side
        )
        return SidedGlove(sim, config.side, faults)
    if config.glove == "replay":
        from .replay import open_replay

        assert config.replay_path is not None  # checked by the config
        return open_replay(config.replay_path, config.replay_episode, config.glove_rate, config.replay_loop, clock)
    from .live import TAKEOVER_AFTER_S, LiveGlove
    from .protocol import load_key

    live = LiveGlove(
        config.live_port,
        host=config.live_host,
        fmt=config.live_format,
        transport=config.live_transport,
        faults=faults,
        clock=clock,
        key=load_key(config.live_key_file) if config.live_format == "anydexrt" else None,
        takeover_after_s=max(TAKEOVER_AFTER_S, 2 * config.safety.stop_after_s),
    )
    return SidedGlove(live, config.side, faults)
