#!/usr/bin/env bash
# The whole LeRobot loop with this plugin, on embedded defaults (sim glove, sim tracker, mock arm, mock
# Wuji hand), with no step in between: calibrate -> record -> replay -> train (ACT) -> roll the policy out
# (on the mock hand and on the simulated CAN hand) -> re-retarget the recording for another hand.
# On the real system use --teleop.glove=live --teleop.tracker=openvr --robot.arm=flexiv --robot.hand=wuji
# (install the extras: pip install 'lerobot_teleoperator_anydexrt[flexiv,wuji,vive]') and a real camera
# (--robot.cameras=...) instead of --robot.sim_camera=true.
set -euo pipefail
out=${1:-outputs/example}
root="$out/dataset"

# Once per operator and robot hand: free exploration, anchors, pinch captures, training, report.
lerobot-calibrate --teleop.type=anydexrt_manus --teleop.id=alice --teleop.glove=sim

# Record demonstrations (the calibration of --teleop.id is used). The sim camera gives ACT the image it
# needs; --dataset.video=false stores it as PNG (no FFmpeg needed).
lerobot-record --robot.type=anydexrt_flexiv_wuji --robot.id=rizon_wuji --robot.sim_camera=true \
  --teleop.type=anydexrt_manus --teleop.id=alice \
  --dataset.repo_id=local/anydexrt_example --dataset.root="$root" --dataset.num_episodes=2 \
  --dataset.episode_time_s=5 --dataset.reset_time_s=1 --dataset.fps=30 \
  --dataset.single_task="pick the cube" --dataset.push_to_hub=false --dataset.video=false \
  --display_data=false --play_sounds=false </dev/null

# Replay episode 0 on the robot.
lerobot-replay --robot.type=anydexrt_flexiv_wuji --robot.id=rizon_wuji \
  --dataset.repo_id=local/anydexrt_example --dataset.root="$root" --dataset.episode=0 --play_sounds=false

# Train a policy on the recording as written (ACT without a pretrained backbone: nothing is downloaded).
lerobot-train --dataset.repo_id=local/anydexrt_example --dataset.root="$root" --policy.type=act \
  --policy.device=cpu --policy.push_to_hub=false --policy.pretrained_backbone_weights=null \
  --steps=10 --save_freq=10 --batch_size=2 --num_workers=0 --wandb.enable=false --output_dir="$out/train"

# Run the checkpoint on the robot: the mock hand, then the simulated CAN hand (CAN protocol in-process).
policy="$out/train/checkpoints/last/pretrained_model"
for hand in mock can_sim; do
  lerobot-rollout --strategy.type=base --robot.type=anydexrt_flexiv_wuji --robot.hand="$hand" \
    --robot.sim_camera=true --policy.path="$policy" --policy.device=cpu --duration=5 --fps=30 \
    --task="pick the cube" --play_sounds=false </dev/null
done

# The raw glove stream is in every recorded action: re-retarget the recording for the LEAP hand.
anydexrt train --from-calibration alice --hand leap   # from the stored captures, no glove
anydexrt reretarget --dataset "$root" --hand leap --teleop-id alice --out "$out/dataset_leap"
