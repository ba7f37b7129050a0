#!/usr/bin/env bash
# The left hand and both hands with LeRobot's scripts, on embedded defaults (sim gloves, sim trackers, mock
# arms, mock Wuji hands). On the real system give each side its devices: --teleop.left.glove=live
# --teleop.left.live_port=9871 --teleop.left.tracker=openvr --teleop.left.tracker_serial=... and the same
# under --teleop.right.*, --robot.left.arm=flexiv --robot.left.robot_sn=... --robot.left.hand=wuji ...
set -euo pipefail
out=${1:-outputs/example-two-hands}
common=(--dataset.num_episodes=1 --dataset.episode_time_s=5 --dataset.reset_time_s=1 --dataset.fps=30
  --dataset.single_task="pick the cube" --dataset.push_to_hub=false --dataset.video=false
  --display_data=false --play_sounds=false)

# A left glove on a left Wuji hand: the side selects the left hand model (wuji_left) on both devices.
lerobot-calibrate --teleop.type=anydexrt_manus --teleop.side=left --teleop.id=alice_left --teleop.glove=sim
lerobot-record --robot.type=anydexrt_flexiv_wuji --robot.side=left --robot.sim_camera=true \
  --teleop.type=anydexrt_manus --teleop.side=left --teleop.id=alice_left \
  --dataset.repo_id=local/anydexrt_left --dataset.root="$out/left" "${common[@]}" </dev/null

# Both hands: calibrates alice_left, then alice_right (one calibration per side).
lerobot-calibrate --teleop.type=anydexrt_bi_manus --teleop.id=alice
lerobot-record --robot.type=anydexrt_bi_flexiv_wuji --robot.left.sim_camera=true \
  --teleop.type=anydexrt_bi_manus --teleop.id=alice \
  --dataset.repo_id=local/anydexrt_both --dataset.root="$out/both" "${common[@]}" </dev/null

# Train on the two-handed recording, roll the policy out on both arms.
lerobot-train --dataset.repo_id=local/anydexrt_both --dataset.root="$out/both" --policy.type=act \
  --policy.device=cpu --policy.push_to_hub=false --policy.pretrained_backbone_weights=null \
  --steps=10 --batch_size=2 --output_dir="$out/train"
lerobot-rollout --strategy.type=base --robot.type=anydexrt_bi_flexiv_wuji --robot.left.sim_camera=true \
  --policy.path="$out/train/checkpoints/last/pretrained_model" --policy.device=cpu --duration=5 --fps=30 \
  --task="pick the cube" --play_sounds=false

# Re-retarget the left side of the two-handed recording (from its raw left glove stream).
anydexrt reretarget --dataset "$out/both" --side left --hand wuji --teleop-id alice_left --out "$out/both_left_again"
