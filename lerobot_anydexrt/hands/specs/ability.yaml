# PSYONIC Ability Hand, right, large (6 actuated joints; finger q2 follows q1 by <mimic>). URDF: MIT.
# Its root has the fingers side by side along x with the thumb at -x and the palm facing +y:
# a -90 deg turn about z brings it into the shared convention (palm +x, thumb +y, fingers +z).
name: ability
urdf: $ANYDEXRT_HAND_DIR/ability/ability_right_kinematics.urdf
root_link: base
base_rotation: [0.0, 0.0, -1.5707963267948966]
fingers:
  thumb: {tip_link: thumb_tip}
  index: {tip_link: index_tip}
  middle: {tip_link: middle_tip}
  ring: {tip_link: ring_tip}
  pinky: {tip_link: pinky_tip}
