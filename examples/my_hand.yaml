# A hand spec for your own URDF: everything else (actuated joints, per-finger joint groups, mimic
# coupling, limits, which joints flex or abduct) is read from the URDF. Check it with
#   anydexrt hands check examples/my_hand.yaml
# This example points at the Wuji URDF of the hand-asset folder; replace `urdf` with your file
# (relative to this spec, absolute, or under $ANYDEXRT_HAND_DIR) and the link names with yours.
name: my_hand
urdf: $ANYDEXRT_HAND_DIR/wuji/wuji_right_kinematics.urdf
root_link: right_palm_link
# Optional fixed rotation (roll, pitch, yaw in radians) from the URDF root into the shared convention:
# x palm normal (palm side), y toward the thumb, z from the wrist toward the middle finger.
base_rotation: [0.0, 0.0, 0.0]
fingers:
  thumb: {tip_link: right_finger1_tip_link}
  index: {tip_link: right_finger2_tip_link, tip_offset: [0.0, 0.0, 0.0]}
  middle: {tip_link: right_finger3_tip_link}
  ring: {tip_link: right_finger4_tip_link}
  pinky: {tip_link: right_finger5_tip_link}   # a 4-finger hand omits pinky
# Optional per finger, for the human-like robot samples and anchors:
#   coupling: 0.667            DIP = ratio x PIP flexion (default 2/3 on fingers; false: independent)
#   abduction_limit_deg: 30    abduction either side of neutral (default 30 on fingers; false: the URDF's range)
#   flexion_joints: [...], abduction_joints: [...]   when the roles read from the URDF are wrong
