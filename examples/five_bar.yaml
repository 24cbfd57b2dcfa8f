# The two planar five-bar fingers of thesis Appendix A.8 pinching a block between their fingertips.
# At the default configuration (theta1 = 90 deg, theta2 = 45 deg for both fingers) the fingertips are
# at (0.2119, 0.1316) and (0.2519, 0.1316), 0.04 m apart and facing each other (urdf/README.md).
# Planar grasp: points and normals are 2-vectors (xy), per-contact coordinates [l, n, w] with
# l = (n_y, -n_x); point contacts transmit (f_l, f_n).
name: five_bar
description: two five-bar fingers squeezing a block, point contacts, 1 N preload
hand: five_bar
q: {left_theta1: 1.5707963267948966, left_theta2: 0.7853981633974483,
    right_theta1: 1.5707963267948966, right_theta2: 0.7853981633974483}
object: {position: [0.2319, 0.1316], rpy: [0, 0, 0]}       # the block's center, midway between the tips
contacts:                                   # point omitted: the fingertip frame origin
  - {finger: left,  kind: point, normal: [1, 0],  force: [0, 1.0], mu: 0.5,
     structural_compliance: {diag: [2.0e-4, 1.0e-4, 1.0e-2]}}   # [l, n, w] at the fingertip
  - {finger: right, kind: point, normal: [-1, 0], force: [0, 1.0], mu: 0.5,
     structural_compliance: {diag: [2.0e-4, 1.0e-4, 1.0e-2]}}
# servo stiffness (N m/rad) of section 3.8, over left_theta1 left_theta2 right_theta1 right_theta2
joint_stiffness: {diag: [1.43, 1.51, 1.43, 1.51]}
characteristic_length: 0.02
