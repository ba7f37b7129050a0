# LEAP hand, right (16 actuated joints named "0".."15", 4 fingers). URDF: dex-urdf, MIT.
name: leap
urdf: $ANYDEXRT_HAND_DIR/leap/leap_right_kinematics.urdf
root_link: base
fingers:
  thumb: {tip_link: thumb_tip_head}
  index: {tip_link: index_tip_head}
  middle: {tip_link: middle_tip_head}
  ring: {tip_link: ring_tip_head}
