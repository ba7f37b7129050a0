# Shadow Dexterous Hand E3M5, right (24 joints: 22 finger + 2 wrist). URDF: dex-urdf from sr_common, BSD-3 / Apache-2.0.
# The wrist joints WRJ1/WRJ2 sit between the root and every finger: hold them at 0 so they do not
# count as finger joints. The real hand couples J1 to J2 by tendon; the URDF leaves them independent,
# so the human-like sampler couples them (DIP = 2/3 PIP by default).
name: shadow
urdf: $ANYDEXRT_HAND_DIR/shadow/shadow_right_kinematics.urdf
root_link: world
fixed_joints: {WRJ1: 0.0, WRJ2: 0.0}
fingers:
  thumb: {tip_link: thtip}
  index: {tip_link: fftip}
  middle: {tip_link: mftip}
  ring: {tip_link: rftip}
  pinky: {tip_link: lftip}
