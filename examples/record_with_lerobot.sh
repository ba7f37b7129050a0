#!/usr/bin/env bash
# The LeRobot workflow with this plugin, on embedded defaults (sim glove, sim tracker, mock arm, mock
# Wuji hand). On the real system use --teleop.glove=live --teleop.tracker=openvr --robot.arm=flexiv
# --robot.hand=wuji (install the extras: pip install 'lerobot_teleoperator_anydexrt[flexiv,wuji,vive]').
set -euo pipefail
root=${1:-outputs/example-dataset}

# Once per operator and robot hand: free exploration, anchors, pinch captures, training, report.
lerobot-calibrate --teleop.type=anydexrt_manus --teleop.id=alice --teleop.glove=sim

# Record demonstrations (the calibration of --teleop.id is used).
lerobot-record --robot.type=anydexrt_flexiv_wuji --robot.id=rizon_wuji --robot.sim_camera=true \
  --teleop.type=anydexrt_manus --teleop.id=alice \
  --dataset.repo_id=local/anydexrt_example --dataset.root="$root" --dataset.num_episodes=2 \
  --dataset.episode_time_s=5 --dataset.reset_time_s=1 --dataset.fps=30 \
  --dataset.single_task="pick the cube" --dataset.push_to_hub=false --dataset.video=false \
  --display_data=false --play_sounds=false </dev/null

# Replay episode 0 on the robot.
lerobot-replay --robot.type=anydexrt_flexiv_wuji --robot.id=rizon_wuji \
  --dataset.repo_id=local/anydexrt_example --dataset.root="$root" --dataset.episode=0

# Train a policy on it (ACT without a pretrained backbone: nothing is downloaded).
lerobot-train --dataset.repo_id=local/anydexrt_example --dataset.root="$root" --policy.type=act \
  --policy.device=cpu --policy.push_to_hub=false --policy.pretrained_backbone_weights=null \
  --steps=10 --batch_size=2 --output_dir=outputs/example-train
