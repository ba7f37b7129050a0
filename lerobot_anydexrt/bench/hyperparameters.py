"""What each benchmarked method asks a user to set (Table 2): per hand, and tuned once for every hand.

`per_hand`: what a user sets for each new hand beyond the hand spec every method reads (URDF, fingertip
links, finger joint groups). `tuned`: settings whose values were chosen once by measurement and are used
on every hand (AnyDexRT's: the defaults docs/decisions.md measures, of training, the contact refinement
and the solver; GeoRT's loss weights and optimiser; dex-retargeting's loss and filter settings).
Presentation only: the lists decide no result, so editing them leaves the code fingerprint as it is.
"""

from __future__ import annotations

from lerobot_anydexrt.baselines.geort import LOSS_TERMS as GEORT_LOSS_TERMS

_ANYDEXRT_TUNED = (
    # TrainConfig and TrainingConstants (retarget/training.py)
    "points_per_epoch",
    "hand_scales",
    "lr",
    "lr_final_ratio",
    "distance_group",
    "input_jitter",
    "robot_headroom",
    "global_motion_weight",
    "global_motion_thumb_factor",
    "pinch_weight",
    "contact_batch",
    "contact_average",
    "contact_shift_m",
    "contact_scale",
    "contact_widen_m",
    # ContactConfig (retarget/contact.py), the settings the default "refine" mode uses
    "low",
    "high",
    "open_gap_m",
    "far_gap_m",
    "touch_gap_m",
    "touch_fade_m",
    "hold_open_m",
    "neighbours",
    "frame_weight_m",
    "smoothing",
    "max_weight_step",
    "partner_margin",
    "ik_steps",
    # SolverConfig (retarget/solver.py)
    "continuity_m",
    "blend",
    "ik_iters",
    "reach_sampler",
    "reach_margin_m",
)
_DEX_RETARGETING_PER_HAND = (
    "scaling_factor",
    "target_origin_link_names",
    "target_task_link_names",
    "target_link_human_indices",
    "wrist-frame alignment",
)
_DEX_RETARGETING_TUNED = ("huber_delta", "normal_delta", "low_pass_alpha")

PER_HAND: dict[str, tuple[str, ...]] = {
    "anydexrt": (),
    "geort": (),
    "optimization-vector": _DEX_RETARGETING_PER_HAND,
    "dexpilot": _DEX_RETARGETING_PER_HAND,
}
TUNED: dict[str, tuple[str, ...]] = {
    "anydexrt": _ANYDEXRT_TUNED,
    "geort": (*(f"{t} weight" for t in GEORT_LOSS_TERMS), "lr", "batch"),
    "optimization-vector": _DEX_RETARGETING_TUNED,
    "dexpilot": (*_DEX_RETARGETING_TUNED, "project_dist", "escape_dist", "eta1", "eta2"),
}


def hyperparameters(method: str) -> tuple[str, ...]:
    """Every setting of `method` that Table 2 counts: per hand, then tuned."""
    return PER_HAND[method] + TUNED[method]
