# Wonik Allegro hand, right (16 actuated joints, 4 fingers). URDF: dex-urdf, BSD.
name: allegro
urdf: $ANYDEXRT_HAND_DIR/allegro/allegro_right_kinematics.urdf
root_link: base_link
fingers:
  thumb: {tip_link: link_15.0_tip}
  index: {tip_link: link_3.0_tip}
  middle: {tip_link: link_7.0_tip}
  ring: {tip_link: link_11.0_tip}
