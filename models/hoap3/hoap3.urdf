<?xml version="1.0"?>
<!--
  Fujitsu HOAP-3 humanoid, rhr simulation model (28 actuated revolute joints).
  Written for rhr from the published figures collected in the facts file; see README.md
  in this directory for the origin of every figure and every modelling choice.
  Units: metres, kilograms, radians, newton-metres.  Frames: x forward, y left, z up.
  Every link frame is parallel to base_link at the zero pose (standing straight, arms
  hanging), so all joint origins carry rpy="0 0 0" and all axes are +-x, +-y or +-z.
  Inertias are those of uniform-density boxes equal to the collision boxes of each link.
-->
<robot name="hoap3">
  <material name="grey"><color rgba="0.75 0.75 0.78 1"/></material>

  <!-- ============================== trunk ============================== -->
  <!-- waist / pelvis link (root). Origin on the waist joint axis; the legs hang from it. -->
  <link name="base_link">
    <inertial>
      <origin xyz="-0.035 0 -0.025" rpy="0 0 0"/>
      <mass value="0.417"/>
      <inertia ixx="0.000545575" ixy="0" ixz="0" iyy="0.000295375" iyz="0" izz="0.00059075"/>
    </inertial>
    <visual>
      <origin xyz="-0.035 0 -0.025" rpy="0 0 0"/>
      <geometry><box size="0.07 0.11 0.06"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.035 0 -0.025" rpy="0 0 0"/>
      <geometry><box size="0.07 0.11 0.06"/></geometry>
    </collision>
  </link>
  <!-- accelerometer / gyro frame, figure as published for the waist link -->
  <link name="imu_link"/>
  <joint name="imu_link_joint" type="fixed">
    <parent link="base_link"/>
    <child link="imu_link"/>
    <origin xyz="-0.0325 0 0.1095" rpy="0 0 0"/>
  </joint>
  <!-- waist pitch: positive bends the chest forward -->
  <joint name="waist" type="revolute">
    <parent link="base_link"/>
    <child link="chest"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.000000" upper="0.610865" effort="4.5" velocity="5.5"/>
  </joint>
  <!-- chest: frame on the waist joint axis -->
  <link name="chest">
    <inertial>
      <origin xyz="-0.035 0 0.0725" rpy="0 0 0"/>
      <mass value="3.26"/>
      <inertia ixx="0.0126665" ixy="0" ixz="0" iyy="0.00962379" iyz="0" izz="0.0108667"/>
    </inertial>
    <visual>
      <origin xyz="-0.035 0 0.0725" rpy="0 0 0"/>
      <geometry><box size="0.12 0.16 0.145"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.035 0 0.0725" rpy="0 0 0"/>
      <geometry><box size="0.12 0.16 0.145"/></geometry>
    </collision>
  </link>

  <!-- ============================== head ============================== -->
  <!-- head pan: positive turns the face to the left -->
  <joint name="head_pan" type="revolute">
    <parent link="chest"/>
    <child link="head_pan_link"/>
    <origin xyz="-0.035 0 0.125" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.047198" upper="1.047198" effort="1.5" velocity="5.5"/>
  </joint>
  <!-- neck -->
  <link name="head_pan_link">
    <inertial>
      <origin xyz="0.0075 0 0.0515" rpy="0 0 0"/>
      <mass value="0.071"/>
      <inertia ixx="7.22366e-05" ixy="0" ixz="0" iyy="6.80949e-05" iyz="0" izz="1.47917e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0075 0 0.0515" rpy="0 0 0"/>
      <geometry><box size="0.03 0.04 0.103"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.0075 0 0.0515" rpy="0 0 0"/>
      <geometry><box size="0.03 0.04 0.103"/></geometry>
    </collision>
  </link>
  <!-- head tilt: positive looks up, negative looks down -->
  <joint name="head_tilt" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0.015 0 0.103" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.785398" upper="0.261799" effort="1.5" velocity="5.5"/>
  </joint>
  <!-- tilt-roll bracket (no published mass; a small plausible mass keeps the dynamics sound) -->
  <link name="head_tilt_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="6.66667e-07" ixy="0" ixz="0" iyy="6.66667e-07" iyz="0" izz="6.66667e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.02"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.02"/></geometry>
    </collision>
  </link>
  <!-- head roll: positive (right-hand rule about +x) tips the top of the head to the right -->
  <joint name="head_roll" type="revolute">
    <parent link="head_tilt_link"/>
    <child link="head"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.261799" upper="0.261799" effort="1.5" velocity="5.5"/>
  </joint>
  <!-- head (head-roll link) -->
  <link name="head">
    <inertial>
      <origin xyz="0.005 0 0.0175" rpy="0 0 0"/>
      <mass value="0.412"/>
      <inertia ixx="0.000793958" ixy="0" ixz="0" iyy="0.000721858" iyz="0" izz="0.000758767"/>
    </inertial>
    <visual>
      <origin xyz="0.005 0 0.0175" rpy="0 0 0"/>
      <geometry><box size="0.1 0.11 0.105"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.005 0 0.0175" rpy="0 0 0"/>
      <geometry><box size="0.1 0.11 0.105"/></geometry>
    </collision>
  </link>
  <!-- cameras: optical axis along +x of the frame (link convention, not optical z-forward) -->
  <link name="r_camera"/>
  <joint name="r_camera_joint" type="fixed">
    <parent link="head"/>
    <child link="r_camera"/>
    <origin xyz="0.05 -0.03 -0.004" rpy="0 0 0"/>
  </joint>
  <link name="l_camera"/>
  <joint name="l_camera_joint" type="fixed">
    <parent link="head"/>
    <child link="l_camera"/>
    <origin xyz="0.05 0.03 -0.004" rpy="0 0 0"/>
  </joint>

  <!-- ============================== right leg ============================== -->
  <!-- hip yaw (about +z) -->
  <joint name="r_hip_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="r_hip_yaw_link"/>
    <origin xyz="-0.035 -0.039 -0.055" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.570796" upper="0.523599" effort="3" velocity="5.5"/>
  </joint>
  <link name="r_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="0.0587"/>
      <inertia ixx="8.805e-06" ixy="0" ixz="0" iyy="1.22292e-05" iyz="0" izz="1.22292e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.04 0.03 0.03"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.04 0.03 0.03"/></geometry>
    </collision>
  </link>
  <!-- hip roll (about +x): positive swings the foot towards +y -->
  <joint name="r_hip_roll" type="revolute">
    <parent link="r_hip_yaw_link"/>
    <child link="r_hip_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.523599" upper="0.349066" effort="4.5" velocity="5.5"/>
  </joint>
  <link name="r_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.21"/>
      <inertia ixx="5.6e-05" ixy="0" ixz="0" iyy="7.175e-05" iyz="0" izz="7.175e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.04 0.04"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.04 0.04"/></geometry>
    </collision>
  </link>
  <!-- hip pitch (about +y): negative swings the leg forward (flexion) -->
  <joint name="r_hip_pitch" type="revolute">
    <parent link="r_hip_roll_link"/>
    <child link="r_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.396263" upper="1.221730" effort="3" velocity="5.5"/>
  </joint>
  <link name="r_thigh">
    <inertial>
      <origin xyz="0 0 -0.0525" rpy="0 0 0"/>
      <mass value="0.519"/>
      <inertia ixx="0.000584956" ixy="0" ixz="0" iyy="0.000584956" iyz="0" izz="0.00021625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0525" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.105"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0525" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.105"/></geometry>
    </collision>
  </link>
  <!-- knee (about +y): positive flexes (foot moves back) -->
  <joint name="r_knee" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shank"/>
    <origin xyz="0 0 -0.105" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.087266" upper="2.268928" effort="4.5" velocity="5.5"/>
  </joint>
  <link name="r_shank">
    <inertial>
      <origin xyz="0 0 -0.0525" rpy="0 0 0"/>
      <mass value="0.328"/>
      <inertia ixx="0.0003567" ixy="0" ixz="0" iyy="0.0003567" iyz="0" izz="0.0001107"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0525" rpy="0 0 0"/>
      <geometry><box size="0.045 0.045 0.105"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0525" rpy="0 0 0"/>
      <geometry><box size="0.045 0.045 0.105"/></geometry>
    </collision>
  </link>
  <!-- ankle pitch (about +y): positive points the toe down -->
  <joint name="r_ankle_pitch" type="revolute">
    <parent link="r_shank"/>
    <child link="r_ankle_link"/>
    <origin xyz="0 0 -0.105" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.047198" upper="1.047198" effort="4.5" velocity="5.5"/>
  </joint>
  <link name="r_ankle_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.195"/>
      <inertia ixx="5.2e-05" ixy="0" ixz="0" iyy="5.2e-05" iyz="0" izz="5.2e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.04"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.04"/></geometry>
    </collision>
  </link>
  <!-- ankle roll (about +x) -->
  <joint name="r_ankle_roll" type="revolute">
    <parent link="r_ankle_link"/>
    <child link="r_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.436332" upper="0.436332" effort="3" velocity="5.5"/>
  </joint>
  <!-- foot: box whose bottom face is the sole (0.108 x 0.073 m), sole plane 0.040 below the ankle axis -->
  <link name="r_foot">
    <inertial>
      <origin xyz="0.014 -0.005 -0.03" rpy="0 0 0"/>
      <mass value="0.154"/>
      <inertia ixx="7.35222e-05" ixy="0" ixz="0" iyy="0.000154821" iyz="0" izz="0.000218077"/>
    </inertial>
    <visual>
      <origin xyz="0.014 -0.005 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.108 0.073 0.02"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.014 -0.005 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.108 0.073 0.02"/></geometry>
    </collision>
  </link>
  <!-- sole centre (centre of the sole rectangle) -->
  <link name="r_sole"/>
  <joint name="r_sole_joint" type="fixed">
    <parent link="r_foot"/>
    <child link="r_sole"/>
    <origin xyz="0.014 -0.005 -0.04" rpy="0 0 0"/>
  </joint>
  <!-- contact-switch corners: front/rear x left/right -->
  <link name="r_sole_fl"/>
  <joint name="r_sole_fl_joint" type="fixed">
    <parent link="r_foot"/>
    <child link="r_sole_fl"/>
    <origin xyz="0.068 0.0315 -0.04" rpy="0 0 0"/>
  </joint>
  <link name="r_sole_fr"/>
  <joint name="r_sole_fr_joint" type="fixed">
    <parent link="r_foot"/>
    <child link="r_sole_fr"/>
    <origin xyz="0.068 -0.0415 -0.04" rpy="0 0 0"/>
  </joint>
  <link name="r_sole_rl"/>
  <joint name="r_sole_rl_joint" type="fixed">
    <parent link="r_foot"/>
    <child link="r_sole_rl"/>
    <origin xyz="-0.04 0.0315 -0.04" rpy="0 0 0"/>
  </joint>
  <link name="r_sole_rr"/>
  <joint name="r_sole_rr_joint" type="fixed">
    <parent link="r_foot"/>
    <child link="r_sole_rr"/>
    <origin xyz="-0.04 -0.0415 -0.04" rpy="0 0 0"/>
  </joint>

  <!-- ============================== left leg ============================== -->
  <!-- hip yaw (about +z) -->
  <joint name="l_hip_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="l_hip_yaw_link"/>
    <origin xyz="-0.035 0.039 -0.055" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.523599" upper="1.570796" effort="3" velocity="5.5"/>
  </joint>
  <link name="l_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="0.0587"/>
      <inertia ixx="8.805e-06" ixy="0" ixz="0" iyy="1.22292e-05" iyz="0" izz="1.22292e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.04 0.03 0.03"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.04 0.03 0.03"/></geometry>
    </collision>
  </link>
  <!-- hip roll (about +x): positive swings the foot towards +y -->
  <joint name="l_hip_roll" type="revolute">
    <parent link="l_hip_yaw_link"/>
    <child link="l_hip_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.349066" upper="0.523599" effort="4.5" velocity="5.5"/>
  </joint>
  <link name="l_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.21"/>
      <inertia ixx="5.6e-05" ixy="0" ixz="0" iyy="7.175e-05" iyz="0" izz="7.175e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.04 0.04"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.04 0.04"/></geometry>
    </collision>
  </link>
  <!-- hip pitch (about +y): negative swings the leg forward (flexion) -->
  <joint name="l_hip_pitch" type="revolute">
    <parent link="l_hip_roll_link"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.396263" upper="1.221730" effort="3" velocity="5.5"/>
  </joint>
  <link name="l_thigh">
    <inertial>
      <origin xyz="0 0 -0.0525" rpy="0 0 0"/>
      <mass value="0.519"/>
      <inertia ixx="0.000584956" ixy="0" ixz="0" iyy="0.000584956" iyz="0" izz="0.00021625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0525" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.105"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0525" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.105"/></geometry>
    </collision>
  </link>
  <!-- knee (about +y): positive flexes (foot moves back) -->
  <joint name="l_knee" type="revolute">
    <parent link="l_thigh"/>
    <child link="l_shank"/>
    <origin xyz="0 0 -0.105" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.087266" upper="2.268928" effort="4.5" velocity="5.5"/>
  </joint>
  <link name="l_shank">
    <inertial>
      <origin xyz="0 0 -0.0525" rpy="0 0 0"/>
      <mass value="0.328"/>
      <inertia ixx="0.0003567" ixy="0" ixz="0" iyy="0.0003567" iyz="0" izz="0.0001107"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0525" rpy="0 0 0"/>
      <geometry><box size="0.045 0.045 0.105"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0525" rpy="0 0 0"/>
      <geometry><box size="0.045 0.045 0.105"/></geometry>
    </collision>
  </link>
  <!-- ankle pitch (about +y): positive points the toe down -->
  <joint name="l_ankle_pitch" type="revolute">
    <parent link="l_shank"/>
    <child link="l_ankle_link"/>
    <origin xyz="0 0 -0.105" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.047198" upper="1.047198" effort="4.5" velocity="5.5"/>
  </joint>
  <link name="l_ankle_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.195"/>
      <inertia ixx="5.2e-05" ixy="0" ixz="0" iyy="5.2e-05" iyz="0" izz="5.2e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.04"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.04"/></geometry>
    </collision>
  </link>
  <!-- ankle roll (about +x) -->
  <joint name="l_ankle_roll" type="revolute">
    <parent link="l_ankle_link"/>
    <child link="l_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.436332" upper="0.436332" effort="3" velocity="5.5"/>
  </joint>
  <!-- foot: box whose bottom face is the sole (0.108 x 0.073 m), sole plane 0.040 below the ankle axis -->
  <link name="l_foot">
    <inertial>
      <origin xyz="0.014 0.005 -0.03" rpy="0 0 0"/>
      <mass value="0.154"/>
      <inertia ixx="7.35222e-05" ixy="0" ixz="0" iyy="0.000154821" iyz="0" izz="0.000218077"/>
    </inertial>
    <visual>
      <origin xyz="0.014 0.005 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.108 0.073 0.02"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.014 0.005 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.108 0.073 0.02"/></geometry>
    </collision>
  </link>
  <!-- sole centre (centre of the sole rectangle) -->
  <link name="l_sole"/>
  <joint name="l_sole_joint" type="fixed">
    <parent link="l_foot"/>
    <child link="l_sole"/>
    <origin xyz="0.014 0.005 -0.04" rpy="0 0 0"/>
  </joint>
  <!-- contact-switch corners: front/rear x left/right -->
  <link name="l_sole_fl"/>
  <joint name="l_sole_fl_joint" type="fixed">
    <parent link="l_foot"/>
    <child link="l_sole_fl"/>
    <origin xyz="0.068 0.0415 -0.04" rpy="0 0 0"/>
  </joint>
  <link name="l_sole_fr"/>
  <joint name="l_sole_fr_joint" type="fixed">
    <parent link="l_foot"/>
    <child link="l_sole_fr"/>
    <origin xyz="0.068 -0.0315 -0.04" rpy="0 0 0"/>
  </joint>
  <link name="l_sole_rl"/>
  <joint name="l_sole_rl_joint" type="fixed">
    <parent link="l_foot"/>
    <child link="l_sole_rl"/>
    <origin xyz="-0.04 0.0415 -0.04" rpy="0 0 0"/>
  </joint>
  <link name="l_sole_rr"/>
  <joint name="l_sole_rr_joint" type="fixed">
    <parent link="l_foot"/>
    <child link="l_sole_rr"/>
    <origin xyz="-0.04 -0.0315 -0.04" rpy="0 0 0"/>
  </joint>

  <!-- ============================== right arm ============================== -->
  <!-- shoulder pitch (about -y): positive raises the arm forward -->
  <joint name="r_shoulder_pitch" type="revolute">
    <parent link="chest"/>
    <child link="r_shoulder_pitch_link"/>
    <origin xyz="-0.035 -0.111 0.125" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="2.443461" effort="3" velocity="5.5"/>
  </joint>
  <link name="r_shoulder_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.21"/>
      <inertia ixx="6.34375e-05" ixy="0" ixz="0" iyy="7.0875e-05" iyz="0" izz="6.34375e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.045 0.04 0.045"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.045 0.04 0.045"/></geometry>
    </collision>
  </link>
  <!-- shoulder roll (about +x): positive swings the hand towards +y -->
  <joint name="r_shoulder_roll" type="revolute">
    <parent link="r_shoulder_pitch_link"/>
    <child link="r_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.570796" upper="0.000000" effort="3" velocity="5.5"/>
  </joint>
  <!-- upper arm, upper part -->
  <link name="r_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <mass value="0.234"/>
      <inertia ixx="0.000135038" ixy="0" ixz="0" iyy="0.000135038" iyz="0" izz="7.8975e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.045 0.045 0.07"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.045 0.045 0.07"/></geometry>
    </collision>
  </link>
  <!-- shoulder yaw (about +z, the upper-arm axis; placed 0.070 down the arm, which does not change the kinematics) -->
  <joint name="r_shoulder_yaw" type="revolute">
    <parent link="r_shoulder_roll_link"/>
    <child link="r_upper_arm"/>
    <origin xyz="0 0 -0.07" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.570796" upper="1.570796" effort="3" velocity="5.5"/>
  </joint>
  <!-- upper arm, lower part with the elbow actuator -->
  <link name="r_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.0205" rpy="0 0 0"/>
      <mass value="0.1965"/>
      <inertia ixx="6.06858e-05" ixy="0" ixz="0" iyy="6.06858e-05" iyz="0" izz="6.63188e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0205" rpy="0 0 0"/>
      <geometry><box size="0.045 0.045 0.041"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0205" rpy="0 0 0"/>
      <geometry><box size="0.045 0.045 0.041"/></geometry>
    </collision>
  </link>
  <!-- elbow (about +y): negative flexes (hand moves forward) -->
  <joint name="r_elbow" type="revolute">
    <parent link="r_upper_arm"/>
    <child link="r_forearm"/>
    <origin xyz="0 0 -0.041" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.007129" upper="0.000000" effort="3" velocity="5.5"/>
  </joint>
  <!-- forearm: elbow -> wrist 0.0478 -->
  <link name="r_forearm">
    <inertial>
      <origin xyz="0 0 -0.0239" rpy="0 0 0"/>
      <mass value="0.216"/>
      <inertia ixx="6.99271e-05" ixy="0" ixz="0" iyy="6.99271e-05" iyz="0" izz="5.76e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0239" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.0478"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0239" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.0478"/></geometry>
    </collision>
  </link>
  <!-- wrist (about +z, the forearm axis) -->
  <joint name="r_wrist" type="revolute">
    <parent link="r_forearm"/>
    <child link="r_hand"/>
    <origin xyz="0 0 -0.0478" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.047198" upper="1.047198" effort="0.36" velocity="5.5"/>
  </joint>
  <!-- hand: palm (wrist to 0.030 below it) plus the fixed thumb on the front (+x) side; no published mass -->
  <link name="r_hand">
    <inertial>
      <origin xyz="0.00142373 0 -0.0227119" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="1.28089e-05" ixy="0" ixz="1.41166e-06" iyy="1.35314e-05" iyz="0" izz="4.53321e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.03 0.025 0.03"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0.006 0 -0.0475" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.035"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.03 0.025 0.03"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.006 0 -0.0475" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.035"/></geometry>
    </collision>
  </link>
  <!-- gripper (about +y): 0 = closed on the thumb, positive opens the finger backwards -->
  <joint name="r_gripper" type="revolute">
    <parent link="r_hand"/>
    <child link="r_finger"/>
    <origin xyz="-0.006 0 -0.03" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.000000" upper="1.047198" effort="0.36" velocity="5.5"/>
  </joint>
  <!-- moving finger of the gripper, opposite the thumb (no published mass) -->
  <link name="r_finger">
    <inertial>
      <origin xyz="0 0 -0.0175" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="4.0625e-06" ixy="0" ixz="0" iyy="3.3125e-06" iyz="0" izz="1.25e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0175" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.035"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0175" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.035"/></geometry>
    </collision>
  </link>
  <!-- grip sensor on the inner face of the thumb -->
  <link name="r_grip_sensor"/>
  <joint name="r_grip_sensor_joint" type="fixed">
    <parent link="r_hand"/>
    <child link="r_grip_sensor"/>
    <origin xyz="0.001 0 -0.05" rpy="0 0 0"/>
  </joint>
  <!-- end effector: between the jaws, 0.055 below the wrist -->
  <link name="r_hand_tip"/>
  <joint name="r_hand_tip_joint" type="fixed">
    <parent link="r_hand"/>
    <child link="r_hand_tip"/>
    <origin xyz="0 0 -0.055" rpy="0 0 0"/>
  </joint>

  <!-- ============================== left arm ============================== -->
  <!-- shoulder pitch (about -y): positive raises the arm forward -->
  <joint name="l_shoulder_pitch" type="revolute">
    <parent link="chest"/>
    <child link="l_shoulder_pitch_link"/>
    <origin xyz="-0.035 0.111 0.125" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.570796" upper="2.443461" effort="3" velocity="5.5"/>
  </joint>
  <link name="l_shoulder_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.21"/>
      <inertia ixx="6.34375e-05" ixy="0" ixz="0" iyy="7.0875e-05" iyz="0" izz="6.34375e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.045 0.04 0.045"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.045 0.04 0.045"/></geometry>
    </collision>
  </link>
  <!-- shoulder roll (about +x): positive swings the hand towards +y -->
  <joint name="l_shoulder_roll" type="revolute">
    <parent link="l_shoulder_pitch_link"/>
    <child link="l_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.000000" upper="1.570796" effort="3" velocity="5.5"/>
  </joint>
  <!-- upper arm, upper part -->
  <link name="l_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <mass value="0.234"/>
      <inertia ixx="0.000135038" ixy="0" ixz="0" iyy="0.000135038" iyz="0" izz="7.8975e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.045 0.045 0.07"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.045 0.045 0.07"/></geometry>
    </collision>
  </link>
  <!-- shoulder yaw (about +z, the upper-arm axis; placed 0.070 down the arm, which does not change the kinematics) -->
  <joint name="l_shoulder_yaw" type="revolute">
    <parent link="l_shoulder_roll_link"/>
    <child link="l_upper_arm"/>
    <origin xyz="0 0 -0.07" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.570796" upper="1.570796" effort="3" velocity="5.5"/>
  </joint>
  <!-- upper arm, lower part with the elbow actuator -->
  <link name="l_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.0205" rpy="0 0 0"/>
      <mass value="0.1965"/>
      <inertia ixx="6.06858e-05" ixy="0" ixz="0" iyy="6.06858e-05" iyz="0" izz="6.63188e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0205" rpy="0 0 0"/>
      <geometry><box size="0.045 0.045 0.041"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0205" rpy="0 0 0"/>
      <geometry><box size="0.045 0.045 0.041"/></geometry>
    </collision>
  </link>
  <!-- elbow (about +y): negative flexes (hand moves forward) -->
  <joint name="l_elbow" type="revolute">
    <parent link="l_upper_arm"/>
    <child link="l_forearm"/>
    <origin xyz="0 0 -0.041" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.007129" upper="0.000000" effort="3" velocity="5.5"/>
  </joint>
  <!-- forearm: elbow -> wrist 0.0478 -->
  <link name="l_forearm">
    <inertial>
      <origin xyz="0 0 -0.0239" rpy="0 0 0"/>
      <mass value="0.216"/>
      <inertia ixx="6.99271e-05" ixy="0" ixz="0" iyy="6.99271e-05" iyz="0" izz="5.76e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0239" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.0478"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0239" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.0478"/></geometry>
    </collision>
  </link>
  <!-- wrist (about +z, the forearm axis) -->
  <joint name="l_wrist" type="revolute">
    <parent link="l_forearm"/>
    <child link="l_hand"/>
    <origin xyz="0 0 -0.0478" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.047198" upper="1.047198" effort="0.36" velocity="5.5"/>
  </joint>
  <!-- hand: palm (wrist to 0.030 below it) plus the fixed thumb on the front (+x) side; no published mass -->
  <link name="l_hand">
    <inertial>
      <origin xyz="0.00142373 0 -0.0227119" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="1.28089e-05" ixy="0" ixz="1.41166e-06" iyy="1.35314e-05" iyz="0" izz="4.53321e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.03 0.025 0.03"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0.006 0 -0.0475" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.035"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.03 0.025 0.03"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.006 0 -0.0475" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.035"/></geometry>
    </collision>
  </link>
  <!-- gripper (about +y): 0 = closed on the thumb, positive opens the finger backwards -->
  <joint name="l_gripper" type="revolute">
    <parent link="l_hand"/>
    <child link="l_finger"/>
    <origin xyz="-0.006 0 -0.03" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.000000" upper="1.047198" effort="0.36" velocity="5.5"/>
  </joint>
  <!-- moving finger of the gripper, opposite the thumb (no published mass) -->
  <link name="l_finger">
    <inertial>
      <origin xyz="0 0 -0.0175" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="4.0625e-06" ixy="0" ixz="0" iyy="3.3125e-06" iyz="0" izz="1.25e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0175" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.035"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0175" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.035"/></geometry>
    </collision>
  </link>
  <!-- grip sensor on the inner face of the thumb -->
  <link name="l_grip_sensor"/>
  <joint name="l_grip_sensor_joint" type="fixed">
    <parent link="l_hand"/>
    <child link="l_grip_sensor"/>
    <origin xyz="0.001 0 -0.05" rpy="0 0 0"/>
  </joint>
  <!-- end effector: between the jaws, 0.055 below the wrist -->
  <link name="l_hand_tip"/>
  <joint name="l_hand_tip_joint" type="fixed">
    <parent link="l_hand"/>
    <child link="l_hand_tip"/>
    <origin xyz="0 0 -0.055" rpy="0 0 0"/>
  </joint>

</robot>
