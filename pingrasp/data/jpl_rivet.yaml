# The JPL-like hand pinching a rivet (thesis Example 3.1 / Appendix A.4.1; urdf/README.md "Placement").
# f1 and the thumb touch the rim of the rivet head at z = 0.1 m; the object frame B is the rivet tip,
# 0.03 m below the contacts. Contact axes follow docs/conventions.md (n into the rivet): the thesis's outward-normal
# axes (l, m, n_out) are (l, -m, -n) here, so A.4.1's C_s has the signs of its (m, n) couplings flipped.
name: jpl_rivet
description: JPL-like hand, f1 + thumb pinching a rivet (Example 3.1 style), complete contacts, 1 N preload
hand: jpl
q: {f1_j1: 0, f1_j2: 0.5235987755982988, f1_j3: 0,
    thumb_j1: 0, thumb_j2: 0.5235987755982988, thumb_j3: 0}
object: {position: [0, 0, 0.07], rpy: [0, 0, 0]}       # B = the rivet tip
contacts:
  - finger: f1
    kind: complete
    point: [0, -0.015, 0.1]
    normal: [0, 1, 0]
    tangent: [0, 0, 1]
    force: [0, 0, 1.0, 0, 0, 0]          # (f_l, f_m, f_n, m_l, m_m, m_n): 1 N squeeze
    mu: 0.7
    m_max: 0.005                         # torsion limit (N m): the slip measures use it
    structural_compliance:               # A.4.1's C_s1 in pingrasp contact axes (m/N, rad/(N m), ...)
      matrix:
        - [1.02e-4,  0.0,      0.14e-4,  0.0,      11.1e-4,  0.0     ]
        - [0.0,      1.71e-4,  0.0,     -9.21e-4,  0.0,      5.32e-4 ]
        - [0.14e-4,  0.0,      0.184e-4, 0.0,      2.64e-4,  0.0     ]
        - [0.0,     -9.21e-4,  0.0,      856.0e-4, 0.0,     -34.6e-4 ]
        - [11.1e-4,  0.0,      2.64e-4,  0.0,      1008.0e-4, 0.0    ]
        - [0.0,      5.32e-4,  0.0,     -34.6e-4,  0.0,      520.0e-4]
  - finger: thumb                        # f1 turned 180 deg about the rivet axis: the same C_s
    kind: complete
    point: [0, 0.015, 0.1]
    normal: [0, -1, 0]
    tangent: [0, 0, 1]
    force: [0, 0, 1.0, 0, 0, 0]
    mu: 0.7
    m_max: 0.005                         # torsion limit (N m): the slip measures use it
    structural_compliance:
      matrix:
        - [1.02e-4,  0.0,      0.14e-4,  0.0,      11.1e-4,  0.0     ]
        - [0.0,      1.71e-4,  0.0,     -9.21e-4,  0.0,      5.32e-4 ]
        - [0.14e-4,  0.0,      0.184e-4, 0.0,      2.64e-4,  0.0     ]
        - [0.0,     -9.21e-4,  0.0,      856.0e-4, 0.0,     -34.6e-4 ]
        - [11.1e-4,  0.0,      2.64e-4,  0.0,      1008.0e-4, 0.0    ]
        - [0.0,      5.32e-4,  0.0,     -34.6e-4,  0.0,      520.0e-4]
# A.4.1's coupled K_theta (N m/rad), over grasp.joint_names = f1_j1 f1_j2 f1_j3 thumb_j1 thumb_j2 thumb_j3
joint_stiffness:
  matrix:
    - [10.0,  0.0,   0.0,  -1.0,  0.0,   0.0 ]
    - [ 0.0,  5.65,  0.0,   0.0, -1.5,   0.0 ]
    - [ 0.0,  0.0,   3.66,  0.0,  0.0,  -1.1 ]
    - [-1.0,  0.0,   0.0,  10.0,  0.0,   0.0 ]
    - [ 0.0, -1.5,   0.0,   0.0,  5.65,  0.0 ]
    - [ 0.0,  0.0,  -1.1,   0.0,  0.0,   3.66]
characteristic_length: 0.1               # r_c (m) for the scaled matrices K† = S K S^T
# Desired stiffness for `pingrasp synthesize` (thesis Example 3.4 style), scaled by r_c (all entries N/m):
# the K_e this grasp has with three times A.4.1's joint stiffness and four times its inter-finger coupling
# (K_θ = 3·[[10,0,0,-4,0,0],[0,5.65,0,0,-3,0],[0,0,3.66,0,0,-2],[-4,0,0,10,0,0],[0,-3,0,0,5.65,0],[0,0,-2,0,0,3.66]]),
# printed to full precision so that it is exactly achievable. Full coupling reaches it; without
# inter-finger coupling ("intra", "none") only the closest admissible K_e is found (§3.5 discussion).
target:
  K_e:
    matrix:
    - [4815.484735539438, 0.0, 0.0, 0.0, 46.765709910563075, 0.0]
    - [0.0, 104367.65507551518, 0.0, -33412.20393226875, 0.0, 0.0]
    - [0.0, 0.0, 6352.563583919447, 0.0, 0.0, 0.0]
    - [0.0, -33412.20393226875, 0.0, 13429.979189412234, 0.0, 0.0]
    - [46.765709910563075, 0.0, 0.0, 0.0, 3563.653075764162, 0.0]
    - [0.0, 0.0, 0.0, 0.0, 0.0, 3014.096850057891]
  scaled: true
  coupling: full
