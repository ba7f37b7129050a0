# Wuji hand, left (Wuji's own left URDF: the right one mirrored in y, `left_*` names). URDF: MIT (Wuji Technology).
name: wuji_left
side: left
urdf: $ANYDEXRT_HAND_DIR/wuji/wuji_left_kinematics.urdf
root_link: left_palm_link
fingers:
  thumb: {tip_link: left_finger1_tip_link}
  index: {tip_link: left_finger2_tip_link}
  middle: {tip_link: left_finger3_tip_link}
  ring: {tip_link: left_finger4_tip_link}
  pinky: {tip_link: left_finger5_tip_link}
