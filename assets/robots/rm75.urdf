<?xml version="1.0"?>
<!-- RealMan RM75-B, written for physv2a from the manufacturer's published numbers
     (rm_models RM75-B.urdf frame convention: link_1..link_7, every axis +z, pi/2 exact;
     limits, velocities, efforts and inertials from the same file, RealManRobot/rm_models
     RM75/urdf/RM75-B/urdf/RM75-B.urdf). Primitive geometry only.
     The TCP (link_7 + 0.13 m along z, the paper's tool offset) is also present as the fixed link "tcp". -->
<robot name="rm75">
  <material name="rm_white"><color rgba="0.92 0.92 0.92 1"/></material>
  <material name="rm_grey"><color rgba="0.35 0.37 0.4 1"/></material>
  <material name="grip"><color rgba="0.15 0.15 0.18 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0.00049987 5.2709e-05 0.060019" rpy="0 0 0"/>
      <mass value="1.862"/>
      <inertia ixx="0.0017232" ixy="-3.1058e-06" ixz="-3.7924e-05" iyy="0.0017051" iyz="1.3691e-06" izz="0.00090158"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="rm_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
      <material name="rm_white"/>
    </visual>
    <!-- Collision: base foot, diameter 107 mm (RealMan RM75 parameter page, 'base diameter 107 mm'); column to J1. -->
    <collision name="foot">
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0535" length="0.1"/></geometry>
    </collision>
    <!-- J1 housing: WHJ60 joint module, diameter 70 mm x 87.35 mm (rm_docs WHJ60), + 5 mm shell -> r 0.04;
         its top stays 0.1 m below the J2 pivot (J2 limit 130 deg, see link_2). -->
    <collision name="column">
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><capsule radius="0.04" length="0.04"/></geometry>
    </collision>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0.000241 -0.013273 -0.00995" rpy="0 0 0"/>
      <mass value="1.574"/>
      <inertia ixx="0.002487573" ixy="9.663e-06" ixz="-7.909e-06" iyy="0.002321038" iyz="0.000179393" izz="0.001450554"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.11"/></geometry>
      <material name="rm_white"/>
    </visual>
    <!-- J2 housing (WHJ60, diameter 70 mm + 5 mm shell), along the J2 axis (link_1 y). -->
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.04" length="0.05"/></geometry>
    </collision>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="-0.000357 -0.106789 0.005329" rpy="0 0 0"/>
      <mass value="1.217"/>
      <inertia ixx="0.003494121" ixy="2.921e-06" ixz="-5.613e-06" iyy="0.000892721" iyz="-0.000583884" izz="0.00344408"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.128 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.256"/></geometry>
      <material name="rm_white"/>
    </visual>
    <!-- Upper arm J2 -> J3 (d3 = 256 mm, RealMan's MDH table: RealManRobot/rm_docs docs/robot/robotParameter/RM75OntologyParameters.md), radius of the WHJ60/WHJ30 housings (0.04). Tube ends keep (r1 + r2 + 5 mm) / (2 sin(phi_min / 2)) from the pivot of the neighbouring joint, phi_min = 180 deg - its limit, so the arm folds to its joint limits without touching itself; the joint housings are their own capsules. -->
    <collision>
      <origin xyz="0 -0.128 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.04" length="0.046"/></geometry>
    </collision>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0.000003 -0.01398 -0.011324" rpy="0 0 0"/>
      <mass value="1.11"/>
      <inertia ixx="0.001836663" ixy="2.259e-06" ixz="-4.216e-06" iyy="0.001498875" iyz="3.7167e-05" izz="0.001062545"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
      <material name="rm_grey"/>
    </visual>
    <!-- J4 housing: WHJ30 joint module, diameter 60 mm x 83.8 mm (rm_docs WHJ30), + 5 mm shell -> r 0.035. -->
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.035" length="0.05"/></geometry>
    </collision>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="-0.000005 -0.084658 0.004747" rpy="0 0 0"/>
      <mass value="0.685"/>
      <inertia ixx="0.001282444" ixy="-5.51e-07" ixz="-6.3e-07" iyy="0.000373013" iyz="-0.000232084" izz="0.001256177"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.105 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.035" length="0.21"/></geometry>
      <material name="rm_white"/>
    </visual>
    <!-- Forearm J4 -> J5 (d5 = 210 mm), WHJ30 housing radius 0.035 (same rule: 0.105 m from J4, 0.08 m from J6). -->
    <collision>
      <origin xyz="0 -0.1175 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.035" length="0.025"/></geometry>
    </collision>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="0.000078 -0.012937 -0.008781" rpy="0 0 0"/>
      <mass value="0.619"/>
      <inertia ixx="0.000627336" ixy="1.636e-06" ixz="-1.345e-06" iyy="0.000542455" iyz="3.497e-05" izz="0.000370291"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.035" length="0.09"/></geometry>
      <material name="rm_grey"/>
    </visual>
    <!-- J6 housing: WHJ10 joint module, diameter 50 mm (rm_docs WHJ10), + 5 mm shell -> r 0.03. -->
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.03" length="0.04"/></geometry>
    </collision>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="-0.000014 -0.078524 0.002819" rpy="0 0 0"/>
      <mass value="0.602"/>
      <inertia ixx="0.000780774" ixy="-1.21e-07" ixz="-4.69e-07" iyy="0.000289973" iyz="-0.000120513" izz="0.000763955"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.072 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.032" length="0.144"/></geometry>
      <material name="rm_white"/>
    </visual>
    <!-- Wrist J6 -> J7 (d7 = 144 mm for RM75-B), WHJ10 housing radius 0.03 (0.08 m from J6). -->
    <collision>
      <origin xyz="0 -0.097 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.03" length="0.034"/></geometry>
    </collision>
  </link>
  <link name="link_7">
    <inertial>
      <origin xyz="0.001094 -0.000077 -0.010119" rpy="0 0 0"/>
      <mass value="0.107"/>
      <inertia ixx="4.4123e-05" ixy="-6.4e-08" ixz="3e-07" iyy="3.5078e-05" iyz="-2.9e-08" izz="6.5445e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.032" length="0.029"/></geometry>
      <material name="rm_grey"/>
    </visual>
    <!-- Output flange of the J7 module (WHJ10, diameter 50 mm + shell -> r 0.03), 30 mm thick. -->
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="joint_1" type="revolute">
    <origin xyz="0 0 0.2405" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.106" upper="3.106" effort="60" velocity="3.14"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2689" upper="2.2689" effort="60" velocity="3.14"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <origin xyz="0 -0.256 0" rpy="1.5707963267948966 0 0"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.106" upper="3.106" effort="30" velocity="3.14"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.356" upper="2.356" effort="30" velocity="3.14"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <origin xyz="0 -0.21 0" rpy="1.5707963267948966 0 0"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.106" upper="3.106" effort="10" velocity="3.14"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.234" upper="2.234" effort="10" velocity="3.14"/>
  </joint>
  <joint name="joint_7" type="revolute">
    <origin xyz="0 -0.144 0" rpy="1.5707963267948966 0 0"/>
    <parent link="link_6"/>
    <child link="link_7"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28" upper="6.28" effort="10" velocity="3.14"/>
  </joint>
  <link name="tcp">
    <visual>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><box size="0.05 0.09 0.04"/></geometry>
      <material name="grip"/>
    </visual>
    <visual>
      <origin xyz="0 0.025 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.06"/></geometry>
      <material name="grip"/>
    </visual>
    <visual>
      <origin xyz="0 -0.025 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.06"/></geometry>
      <material name="grip"/>
    </visual>
    <!-- Gripper (not a RealMan part: the paper's generic parallel gripper with its TCP 0.13 m past the flange): -->
    <!-- body from the flange to the finger roots, then two fingers 60 mm long. -->
    <collision name="gripper_body">
      <origin xyz="0 0 -0.095" rpy="0 0 0"/>
      <geometry><box size="0.05 0.09 0.07"/></geometry>
    </collision>
    <collision name="finger_left">
      <origin xyz="0 0.025 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.06"/></geometry>
    </collision>
    <collision name="finger_right">
      <origin xyz="0 -0.025 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.06"/></geometry>
    </collision>
  </link>
  <joint name="tcp_joint" type="fixed">
    <origin xyz="0 0 0.13" rpy="0 0 0"/>
    <parent link="link_7"/>
    <child link="tcp"/>
  </joint>
</robot>
