# Wuji hand, right (20 actuated joints, 4 per finger; finger1 = thumb). URDF: MIT (Wuji Technology).
name: wuji
urdf: $ANYDEXRT_HAND_DIR/wuji/wuji_right_kinematics.urdf
root_link: right_palm_link
fingers:
  thumb: {tip_link: right_finger1_tip_link}
  index: {tip_link: right_finger2_tip_link}
  middle: {tip_link: right_finger3_tip_link}
  ring: {tip_link: right_finger4_tip_link}
  pinky: {tip_link: right_finger5_tip_link}
