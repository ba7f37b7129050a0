"""Retargeting metrics (the AnyDexRT paper's evaluation) as plain functions over any method's fingertip response.

Wrap a method once, at the level being reported, then score it:

    respond = end_to_end(retarget, hand)                     # what the robot does (FK of solved joints)
    respond = mapper_level(map_fn, table.tips, table.frames) # the mapped targets, before the solver
    motion_consistency(respond, human.fingertips, human.frames)          # GMC / LMC, eps = 5 mm
    frame_to_frame_consistency(respond, trajectory.fingertips, trajectory.frames)
    workspace_coverage(uniform_table.tips, respond_tips(respond, human.fingertips))
    pinch_metrics(true_tips, respond_tips(respond, glove_tips))
"""

from lerobot_anydexrt.metrics.coverage import CoverageResult, workspace_coverage
from lerobot_anydexrt.metrics.motion import (
    MotionResult,
    frame_to_frame_consistency,
    human_motion_directions,
    motion_consistency,
)
from lerobot_anydexrt.metrics.pinch import PinchResult, pinch_metrics
from lerobot_anydexrt.metrics.response import Respond, end_to_end, mapper_level, respond_tips

__all__ = [
    "CoverageResult",
    "MotionResult",
    "PinchResult",
    "Respond",
    "end_to_end",
    "frame_to_frame_consistency",
    "human_motion_directions",
    "mapper_level",
    "motion_consistency",
    "pinch_metrics",
    "respond_tips",
    "workspace_coverage",
]
