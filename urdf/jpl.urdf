<?xml version="1.0"?>
<!-- Stanford/JPL-like three-fingered hand (three revolute joints per finger), dimensioned so that
     finger f1 reproduces J_theta1 of Kao (1990) Appendix A.4.1 (Example 3.1, the rivet grasp) at the
     default ("rivet") configuration. Generated for pingrasp; see urdf/README.md.
     Frames: *_tip = fingertip sphere centre, *_contact = nominal contact point on the sphere;
     both have +z = the inward contact normal (SPEC convention) at the default configuration. -->
<robot name="jpl" xmlns:pingrasp="urn:pingrasp:urdf">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <material name="red"><color rgba="0.8 0.1 0.1 1"/></material>
  <link name="palm">
    <inertial>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00541667" ixy="0" ixz="0" iyy="0.00108333" iyz="0" izz="0.00646667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.16 0.36 0.02"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.16 0.36 0.02"/></geometry>
    </collision>
  </link>
  <link name="f1_base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4e-07" ixy="0" ixz="0" iyy="4e-07" iyz="0" izz="4e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
  <joint name="f1_mount" type="fixed">
    <parent link="palm"/>
    <child link="f1_base"/>
    <origin xyz="0 -0.15379113576837422 0.07460000000000001" rpy="0 -0.5235987755982988 1.5707963267948966"/>
  </joint>
  <link name="f1_link1">
    <inertial>
      <origin xyz="0.0381 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.6e-06" ixy="0" ixz="0" iyy="2.49935e-05" iyz="0" izz="2.49935e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0381 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.0762"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.0381 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.0762"/></geometry>
    </collision>
  </link>
  <joint name="f1_j1" type="revolute">
    <parent link="f1_base"/>
    <child link="f1_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1" velocity="5"/>
  </joint>
  <link name="f1_link2">
    <inertial>
      <origin xyz="0.0254 0 0" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="7.35e-07" ixy="0" ixz="0" iyy="6.8191e-06" iyz="0" izz="6.8191e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.0254 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.007" length="0.0508"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.0254 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.007" length="0.0508"/></geometry>
    </collision>
  </link>
  <joint name="f1_j2" type="revolute">
    <parent link="f1_link1"/>
    <child link="f1_link2"/>
    <origin xyz="0.0762 0 0" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1" velocity="5"/>
  </joint>
  <link name="f1_link3">
    <inertial>
      <origin xyz="0.011 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="3.6e-07" ixy="0" ixz="0" iyy="9.86667e-07" iyz="0" izz="9.86667e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.011 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.022"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.011 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.022"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.022 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0127"/></geometry>
      <material name="red"/>
    </visual>
    <collision>
      <origin xyz="0.022 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0127"/></geometry>
    </collision>
  </link>
  <joint name="f1_j3" type="revolute">
    <parent link="f1_link2"/>
    <child link="f1_link3"/>
    <origin xyz="0.0508 0 0" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="1" velocity="5"/>
  </joint>
  <link name="f1_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="6.4e-09" ixy="0" ixz="0" iyy="6.4e-09" iyz="0" izz="6.4e-09"/>
    </inertial>
  </link>
  <joint name="f1_tip_joint" type="fixed">
    <parent link="f1_link3"/>
    <child link="f1_tip"/>
    <origin xyz="0.022 0 0" rpy="3.141592653589793 -1.5707963267948966 0"/>
  </joint>
  <link name="f1_contact">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="6.4e-09" ixy="0" ixz="0" iyy="6.4e-09" iyz="0" izz="6.4e-09"/>
    </inertial>
  </link>
  <joint name="f1_contact_joint" type="fixed">
    <parent link="f1_link3"/>
    <child link="f1_contact"/>
    <origin xyz="0.022 0 -0.0127" rpy="3.141592653589793 -1.5707963267948966 0"/>
  </joint>
  <link name="f2_base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4e-07" ixy="0" ixz="0" iyy="4e-07" iyz="0" izz="4e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
  <joint name="f2_mount" type="fixed">
    <parent link="palm"/>
    <child link="f2_base"/>
    <origin xyz="0.045 -0.15379113576837422 0.07460000000000001" rpy="0 -0.5235987755982988 1.5707963267948966"/>
  </joint>
  <link name="f2_link1">
    <inertial>
      <origin xyz="0.0381 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.6e-06" ixy="0" ixz="0" iyy="2.49935e-05" iyz="0" izz="2.49935e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0381 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.0762"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.0381 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.0762"/></geometry>
    </collision>
  </link>
  <joint name="f2_j1" type="revolute">
    <parent link="f2_base"/>
    <child link="f2_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1" velocity="5"/>
  </joint>
  <link name="f2_link2">
    <inertial>
      <origin xyz="0.0254 0 0" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="7.35e-07" ixy="0" ixz="0" iyy="6.8191e-06" iyz="0" izz="6.8191e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.0254 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.007" length="0.0508"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.0254 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.007" length="0.0508"/></geometry>
    </collision>
  </link>
  <joint name="f2_j2" type="revolute">
    <parent link="f2_link1"/>
    <child link="f2_link2"/>
    <origin xyz="0.0762 0 0" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1" velocity="5"/>
  </joint>
  <link name="f2_link3">
    <inertial>
      <origin xyz="0.011 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="3.6e-07" ixy="0" ixz="0" iyy="9.86667e-07" iyz="0" izz="9.86667e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.011 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.022"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.011 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.022"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.022 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0127"/></geometry>
      <material name="red"/>
    </visual>
    <collision>
      <origin xyz="0.022 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0127"/></geometry>
    </collision>
  </link>
  <joint name="f2_j3" type="revolute">
    <parent link="f2_link2"/>
    <child link="f2_link3"/>
    <origin xyz="0.0508 0 0" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="1" velocity="5"/>
  </joint>
  <link name="f2_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="6.4e-09" ixy="0" ixz="0" iyy="6.4e-09" iyz="0" izz="6.4e-09"/>
    </inertial>
  </link>
  <joint name="f2_tip_joint" type="fixed">
    <parent link="f2_link3"/>
    <child link="f2_tip"/>
    <origin xyz="0.022 0 0" rpy="3.141592653589793 -1.5707963267948966 0"/>
  </joint>
  <link name="f2_contact">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="6.4e-09" ixy="0" ixz="0" iyy="6.4e-09" iyz="0" izz="6.4e-09"/>
    </inertial>
  </link>
  <joint name="f2_contact_joint" type="fixed">
    <parent link="f2_link3"/>
    <child link="f2_contact"/>
    <origin xyz="0.022 0 -0.0127" rpy="3.141592653589793 -1.5707963267948966 0"/>
  </joint>
  <link name="thumb_base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4e-07" ixy="0" ixz="0" iyy="4e-07" iyz="0" izz="4e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
  <joint name="thumb_mount" type="fixed">
    <parent link="palm"/>
    <child link="thumb_base"/>
    <origin xyz="0 0.15379113576837422 0.07460000000000001" rpy="0 -0.5235987755982987 -1.5707963267948966"/>
  </joint>
  <link name="thumb_link1">
    <inertial>
      <origin xyz="0.0381 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.6e-06" ixy="0" ixz="0" iyy="2.49935e-05" iyz="0" izz="2.49935e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0381 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.0762"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.0381 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.0762"/></geometry>
    </collision>
  </link>
  <joint name="thumb_j1" type="revolute">
    <parent link="thumb_base"/>
    <child link="thumb_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1" velocity="5"/>
  </joint>
  <link name="thumb_link2">
    <inertial>
      <origin xyz="0.0254 0 0" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="7.35e-07" ixy="0" ixz="0" iyy="6.8191e-06" iyz="0" izz="6.8191e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.0254 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.007" length="0.0508"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.0254 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.007" length="0.0508"/></geometry>
    </collision>
  </link>
  <joint name="thumb_j2" type="revolute">
    <parent link="thumb_link1"/>
    <child link="thumb_link2"/>
    <origin xyz="0.0762 0 0" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1" velocity="5"/>
  </joint>
  <link name="thumb_link3">
    <inertial>
      <origin xyz="0.011 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="3.6e-07" ixy="0" ixz="0" iyy="9.86667e-07" iyz="0" izz="9.86667e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.011 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.022"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.011 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.022"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.022 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0127"/></geometry>
      <material name="red"/>
    </visual>
    <collision>
      <origin xyz="0.022 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0127"/></geometry>
    </collision>
  </link>
  <joint name="thumb_j3" type="revolute">
    <parent link="thumb_link2"/>
    <child link="thumb_link3"/>
    <origin xyz="0.0508 0 0" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="1" velocity="5"/>
  </joint>
  <link name="thumb_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="6.4e-09" ixy="0" ixz="0" iyy="6.4e-09" iyz="0" izz="6.4e-09"/>
    </inertial>
  </link>
  <joint name="thumb_tip_joint" type="fixed">
    <parent link="thumb_link3"/>
    <child link="thumb_tip"/>
    <origin xyz="0.022 0 0" rpy="3.141592653589793 -1.5707963267948966 0"/>
  </joint>
  <link name="thumb_contact">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="6.4e-09" ixy="0" ixz="0" iyy="6.4e-09" iyz="0" izz="6.4e-09"/>
    </inertial>
  </link>
  <joint name="thumb_contact_joint" type="fixed">
    <parent link="thumb_link3"/>
    <child link="thumb_contact"/>
    <origin xyz="0.022 0 -0.0127" rpy="3.141592653589793 -1.5707963267948966 0"/>
  </joint>

  <!-- pingrasp extensions (ignored by urdfdom/Pinocchio/MuJoCo) -->
  <pingrasp:finger name="f1" tip="f1_tip"/>
  <pingrasp:finger name="f2" tip="f2_tip"/>
  <pingrasp:finger name="thumb" tip="thumb_tip"/>
  <pingrasp:default joint="f1_j2" value="0.5235987755982988"/>
  <pingrasp:default joint="f2_j2" value="0.5235987755982988"/>
  <pingrasp:default joint="thumb_j2" value="0.5235987755982988"/>
</robot>
