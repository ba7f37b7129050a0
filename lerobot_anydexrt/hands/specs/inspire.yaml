# Inspire RH56 right hand (6 actuated joints; each finger's distal joint follows its proximal joint by <mimic>).
# URDF: dex-urdf, CC BY-NC-SA 4.0 (non-commercial). The URDF root already follows the shared frame convention.
name: inspire
urdf: $ANYDEXRT_HAND_DIR/inspire/inspire_right_kinematics.urdf
# Not shipped (non-commercial licence): where to get it.
urdf_source: github.com/dexsuite/dex-urdf robots/hands/inspire_hand (the right-hand URDF)
root_link: base
fingers:
  thumb: {tip_link: thumb_tip}
  index: {tip_link: index_tip}
  middle: {tip_link: middle_tip}
  ring: {tip_link: ring_tip}
  pinky: {tip_link: pinky_tip}
