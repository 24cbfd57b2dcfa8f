<?xml version="1.0"?>
<!-- Two-fingered planar five-bar manipulator of Kao (1990), Appendix A.8, Fig. A.3, Table A.1.
     Generated for pingrasp; see urdf/README.md for where every number comes from.
     The planar plane is world xy; every joint axis is parallel to world z.
     Each finger is an open tree (links 1-4 and 2-3); the five-bar loop is closed by
     <pingrasp:loop_closure>: the origins of frames *_link4_j4 and *_link3_j4 coincide. -->
<robot name="five_bar" xmlns:pingrasp="urn:pingrasp:urdf">
  <!-- a planar hand: stiffness and Jacobians on [x, y, θz] (every joint moves in the world xy plane) -->
  <pingrasp:planar/>
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <material name="red"><color rgba="0.8 0.1 0.1 1"/></material>
  <link name="palm">
    <inertial>
      <origin xyz="0.2319 -0.06 -0.02" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.000566667" ixy="0" ixz="0" iyy="0.0300333" iyz="0" izz="0.0305333"/>
    </inertial>
    <visual>
      <origin xyz="0.2319 -0.06 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.6 0.08 0.02"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.2319 -0.06 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.6 0.08 0.02"/></geometry>
    </collision>
  </link>
  <link name="left_link1">
    <inertial>
      <origin xyz="0.04765 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="1.8e-06" ixy="0" ixz="0" iyy="7.65841e-05" iyz="0" izz="7.65841e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.04765 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.0953"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.04765 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.0953"/></geometry>
    </collision>
  </link>
  <joint name="left_theta1" type="revolute">
    <parent link="palm"/>
    <child link="left_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="0.6108652381980153" upper="2.181661564992912" effort="5" velocity="10"/>
  </joint>
  <link name="left_link4">
    <inertial>
      <origin xyz="0.1075 0 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.44e-06" ixy="0" ixz="0" iyy="0.000308887" iyz="0" izz="0.000308887"/>
    </inertial>
    <visual>
      <origin xyz="0.1075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.215"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.1075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.215"/></geometry>
    </collision>
  </link>
  <joint name="left_psi1" type="revolute">
    <parent link="left_link1"/>
    <child link="left_link4"/>
    <origin xyz="0.0953 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="10"/>
  </joint>
  <link name="left_link4_j4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <joint name="left_link4_j4_joint" type="fixed">
    <parent link="left_link4"/>
    <child link="left_link4_j4"/>
    <origin xyz="0.1333 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_fingertip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="2e-07" ixy="0" ixz="0" iyy="2e-07" iyz="0" izz="2e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
  <joint name="left_fingertip_joint" type="fixed">
    <parent link="left_link4"/>
    <child link="left_fingertip"/>
    <origin xyz="0.215 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_link2">
    <inertial>
      <origin xyz="0.03175 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="1.08e-06" ixy="0" ixz="0" iyy="2.07012e-05" iyz="0" izz="2.07012e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.03175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.0635"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.03175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.0635"/></geometry>
    </collision>
  </link>
  <joint name="left_theta2" type="revolute">
    <parent link="palm"/>
    <child link="left_link2"/>
    <origin xyz="0.1194 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-0.3490658503988659" upper="2.181661564992912" effort="5" velocity="10"/>
  </joint>
  <link name="left_link3">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="9e-07" ixy="0" ixz="0" iyy="2.71167e-05" iyz="0" izz="2.71167e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.08"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="left_psi2" type="revolute">
    <parent link="left_link2"/>
    <child link="left_link3"/>
    <origin xyz="0.0635 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="10"/>
  </joint>
  <link name="left_link3_j4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <joint name="left_link3_j4_joint" type="fixed">
    <parent link="left_link3"/>
    <child link="left_link3_j4"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <joint name="right_base_joint" type="fixed">
    <parent link="palm"/>
    <child link="right_base"/>
    <origin xyz="0.4638 0 0" rpy="0 3.141592653589793 0"/>
  </joint>
  <link name="right_link1">
    <inertial>
      <origin xyz="0.04765 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="1.8e-06" ixy="0" ixz="0" iyy="7.65841e-05" iyz="0" izz="7.65841e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.04765 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.0953"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.04765 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.0953"/></geometry>
    </collision>
  </link>
  <joint name="right_theta1" type="revolute">
    <parent link="right_base"/>
    <child link="right_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="0.6108652381980153" upper="2.181661564992912" effort="5" velocity="10"/>
  </joint>
  <link name="right_link4">
    <inertial>
      <origin xyz="0.1075 0 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.44e-06" ixy="0" ixz="0" iyy="0.000308887" iyz="0" izz="0.000308887"/>
    </inertial>
    <visual>
      <origin xyz="0.1075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.215"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.1075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.215"/></geometry>
    </collision>
  </link>
  <joint name="right_psi1" type="revolute">
    <parent link="right_link1"/>
    <child link="right_link4"/>
    <origin xyz="0.0953 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="10"/>
  </joint>
  <link name="right_link4_j4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <joint name="right_link4_j4_joint" type="fixed">
    <parent link="right_link4"/>
    <child link="right_link4_j4"/>
    <origin xyz="0.1333 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_fingertip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="2e-07" ixy="0" ixz="0" iyy="2e-07" iyz="0" izz="2e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
  <joint name="right_fingertip_joint" type="fixed">
    <parent link="right_link4"/>
    <child link="right_fingertip"/>
    <origin xyz="0.215 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_link2">
    <inertial>
      <origin xyz="0.03175 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="1.08e-06" ixy="0" ixz="0" iyy="2.07012e-05" iyz="0" izz="2.07012e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.03175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.0635"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.03175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.0635"/></geometry>
    </collision>
  </link>
  <joint name="right_theta2" type="revolute">
    <parent link="right_base"/>
    <child link="right_link2"/>
    <origin xyz="0.1194 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-0.3490658503988659" upper="2.181661564992912" effort="5" velocity="10"/>
  </joint>
  <link name="right_link3">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="9e-07" ixy="0" ixz="0" iyy="2.71167e-05" iyz="0" izz="2.71167e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.08"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="right_psi2" type="revolute">
    <parent link="right_link2"/>
    <child link="right_link3"/>
    <origin xyz="0.0635 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="10"/>
  </joint>
  <link name="right_link3_j4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>
  <joint name="right_link3_j4_joint" type="fixed">
    <parent link="right_link3"/>
    <child link="right_link3_j4"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>

  <!-- pingrasp extensions (ignored by urdfdom/Pinocchio/MuJoCo) -->
  <pingrasp:finger name="left" tip="left_fingertip"/>
  <pingrasp:loop_closure name="left" frame_a="left_link4_j4" frame_b="left_link3_j4" actuated="left_theta1 left_theta2" passive="left_psi1 left_psi2" reference="-1.4010734202808057 1.2094506112605694"/>
  <pingrasp:default joint="left_theta1" value="1.5707963267948966"/>
  <pingrasp:default joint="left_theta2" value="0.7853981633974483"/>
  <pingrasp:default joint="left_psi1" value="-1.4010734202808057"/>
  <pingrasp:default joint="left_psi2" value="1.2094506112605694"/>
  <pingrasp:finger name="right" tip="right_fingertip"/>
  <pingrasp:loop_closure name="right" frame_a="right_link4_j4" frame_b="right_link3_j4" actuated="right_theta1 right_theta2" passive="right_psi1 right_psi2" reference="-1.4010734202808057 1.2094506112605694"/>
  <pingrasp:default joint="right_theta1" value="1.5707963267948966"/>
  <pingrasp:default joint="right_theta2" value="0.7853981633974483"/>
  <pingrasp:default joint="right_psi1" value="-1.4010734202808057"/>
  <pingrasp:default joint="right_psi2" value="1.2094506112605694"/>
</robot>
