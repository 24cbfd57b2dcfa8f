# Four-finger fingertip grasp with the right Allegro hand (example-robot-data): index, middle and ring
# press down on an object from above, the thumb pushes up from below. Soft-finger contacts at the
# fingertip frames; every normal points at the object center (0.097, 0.001, 0.022), so the contact
# forces have no moment about it and (1, 1, 1, 2.41) N nearly balance (resultant ~0.04 N).
name: allegro_four_finger
description: Allegro right hand, four soft fingertip contacts around an object, ~1 N preload
hand: allegro_right_hand
q:
  joint_0.0: -0.1    # index: abduction, then flexion
  joint_1.0: 0.7
  joint_2.0: 0.6
  joint_3.0: 0.5
  joint_4.0: 0.0     # middle
  joint_5.0: 0.7
  joint_6.0: 0.6
  joint_7.0: 0.5
  joint_8.0: 0.1     # ring
  joint_9.0: 0.7
  joint_10.0: 0.6
  joint_11.0: 0.5
  joint_12.0: 1.2    # thumb
  joint_13.0: 0.8
  joint_14.0: 0.75
  joint_15.0: 0.7
object: {position: [0.097, 0.001, 0.022], rpy: [0, 0, 0]}
contacts:                                  # point omitted: the fingertip frame origin
  - {finger: index,  kind: soft, normal: [-0.006, -0.7, -0.714], force: [0, 0, 1.0, 0],
     mu: 0.8, m_max: 0.005, structural_compliance: {diag: [5.0e-4, 5.0e-4, 2.0e-4, 0.05, 0.05, 0.05]}}
  - {finger: middle, kind: soft, normal: [-0.019, 0.025, -1.0], force: [0, 0, 1.0, 0],
     mu: 0.8, m_max: 0.005, structural_compliance: {diag: [5.0e-4, 5.0e-4, 2.0e-4, 0.05, 0.05, 0.05]}}
  - {finger: ring,   kind: soft, normal: [-0.005, 0.718, -0.696], force: [0, 0, 1.0, 0],
     mu: 0.8, m_max: 0.005, structural_compliance: {diag: [5.0e-4, 5.0e-4, 2.0e-4, 0.05, 0.05, 0.05]}}
  - {finger: thumb,  kind: soft, normal: [-0.003, -0.023, 1.0], force: [0, 0, 2.41, 0],
     mu: 0.8, m_max: 0.01, structural_compliance: {diag: [5.0e-4, 5.0e-4, 2.0e-4, 0.05, 0.05, 0.05]}}
joint_stiffness:                           # servo stiffness (N m/rad), diagonal, by joint name
  by_joint:
    joint_0.0: 2.0
    joint_1.0: 3.0
    joint_2.0: 2.0
    joint_3.0: 1.0
    joint_4.0: 2.0
    joint_5.0: 3.0
    joint_6.0: 2.0
    joint_7.0: 1.0
    joint_8.0: 2.0
    joint_9.0: 3.0
    joint_10.0: 2.0
    joint_11.0: 1.0
    joint_12.0: 3.0
    joint_13.0: 3.0
    joint_14.0: 2.0
    joint_15.0: 1.0
characteristic_length: 0.05
