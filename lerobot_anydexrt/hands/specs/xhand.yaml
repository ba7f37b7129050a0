# Robotera XHand, right (12 actuated joints). URDF: dex-urdf-plus; no licence stated by the maker (test use only).
name: xhand
urdf: $ANYDEXRT_HAND_DIR/xhand/xhand_right_kinematics.urdf
# Not shipped (no licence stated by the maker): where to get it.
urdf_source: the maker (Robotera) or github.com/wengmister/dex-urdf-plus robots/hands/xhand (xhand_right.urdf)
root_link: base_link
fingers:
  thumb: {tip_link: right_hand_thumb_rota_tip}
  index: {tip_link: right_hand_index_rota_tip}
  middle: {tip_link: right_hand_mid_tip}
  ring: {tip_link: right_hand_ring_tip}
  pinky: {tip_link: right_hand_pinky_tip}
