<?xml version="1.0"?>
<!--
  Franka Emika Panda hand, free-floating (no arm), as a plain URDF (no xacro).

  Link and joint names follow franka_description (panda_hand, panda_leftfinger,
  panda_rightfinger, panda_finger_joint1/2, panda_hand_tcp). The geometry is NOT the
  Franka meshes: it is a simplified, own-made set of boxes and one cylinder with the
  published key dimensions (docs/simulation.md, Grippers):
    - fingers mounted at z = 0.0584 of panda_hand, prismatic along +y / -y,
      0 .. 0.04 m each, so the opening between the pads is 2 q = 0 .. 0.08 m;
    - palm top at z = 0.066;
    - rubber finger pad box 17.5 x 15.2 x 18.5 mm (x, y, z) centred 45.25 mm along the
      finger (z = 0.0584 + 0.04525 = 0.10365 in panda_hand), fingertips at z = 0.1129;
    - the inner pad faces lie exactly at y = +q (left) and y = -q (right);
    - TCP panda_hand_tcp at z = 0.1034 (the point between the finger pads).

  Grasp convention frame (project-wide, docs/conventions.md, ACRONYM convention):
  panda_grasp_frame sits at the panda_hand origin, rotated +90 deg about z, so that
    x(panda_grasp_frame) = +y(panda_hand)   (finger closing axis),
    y(panda_grasp_frame) = -x(panda_hand),
    z(panda_grasp_frame) = +z(panda_hand)   (approach direction).
  This is the one documented transform between franka_description's hand frame (closing
  along y) and the grasp poses used by the project (closing along x).

  Inertials: each physical link's inertial is the exact composite of its collision shapes
  (boxes and the cylinder) at uniform density for the given mass, expressed at its centre of
  mass with axes parallel to the link frame. Masses: hand 0.73 kg, finger 0.015 kg (the
  values franka_description uses). Pure frame links (TCP, grasp frame) carry a nominal
  1 g / 10 mm cube inertial, so that every link is a valid rigid body for simulators that
  do not lump massless links; it is negligible against the hand.
-->
<robot name="panda_hand">

  <material name="panda_white">
    <color rgba="0.92 0.92 0.92 1.0"/>
  </material>
  <material name="panda_grey">
    <color rgba="0.45 0.45 0.48 1.0"/>
  </material>
  <material name="panda_rubber">
    <color rgba="0.08 0.08 0.08 1.0"/>
  </material>

  <!-- ============================== hand ============================== -->
  <link name="panda_hand">
    <!-- flange / mount: cylinder r 31 mm, 16 mm high, z 0 .. 0.016 -->
    <visual name="mount">
      <origin xyz="0 0 0.008" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.031" length="0.016"/>
      </geometry>
      <material name="panda_grey"/>
    </visual>
    <collision name="mount">
      <origin xyz="0 0 0.008" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.031" length="0.016"/>
      </geometry>
    </collision>
    <!-- palm body: 60 x 204 x 50 mm, z 0.016 .. 0.066 (palm top at 0.066) -->
    <visual name="palm">
      <origin xyz="0 0 0.041" rpy="0 0 0"/>
      <geometry>
        <box size="0.06 0.204 0.05"/>
      </geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="palm">
      <origin xyz="0 0 0.041" rpy="0 0 0"/>
      <geometry>
        <box size="0.06 0.204 0.05"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.0385859" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="2.555265e-03" ixy="0" ixz="0" iyy="4.118081e-04" iyz="0" izz="2.575075e-03"/>
    </inertial>
  </link>

  <!-- ============================== fingers ============================== -->
  <!--
    Finger link frames sit at (0, +-q, 0.0584) of panda_hand, axes parallel to it.
    In the finger frame: the inner pad face is the plane y = 0; the finger body (22 x 16 x 36 mm,
    z 0 .. 0.036) is recessed 4 mm behind it, so only the rubber pad (z 0.036 .. 0.0545)
    touches a grasped object.
  -->
  <link name="panda_leftfinger">
    <visual name="body">
      <origin xyz="0 0.012 0.018" rpy="0 0 0"/>
      <geometry>
        <box size="0.022 0.016 0.036"/>
      </geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="body">
      <origin xyz="0 0.012 0.018" rpy="0 0 0"/>
      <geometry>
        <box size="0.022 0.016 0.036"/>
      </geometry>
    </collision>
    <visual name="pad">
      <origin xyz="0 0.0076 0.04525" rpy="0 0 0"/>
      <geometry>
        <box size="0.0175 0.0152 0.0185"/>
      </geometry>
      <material name="panda_rubber"/>
    </visual>
    <collision name="pad">
      <origin xyz="0 0.0076 0.04525" rpy="0 0 0"/>
      <geometry>
        <box size="0.0175 0.0152 0.0185"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.0107693 0.0256222" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="3.900414e-06" ixy="0" ixz="0" iyy="4.073484e-06" iyz="3.623508e-07" izz="9.126321e-07"/>
    </inertial>
  </link>

  <!-- mirror image of the left finger in y (same frame orientation as panda_hand) -->
  <link name="panda_rightfinger">
    <visual name="body">
      <origin xyz="0 -0.012 0.018" rpy="0 0 0"/>
      <geometry>
        <box size="0.022 0.016 0.036"/>
      </geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="body">
      <origin xyz="0 -0.012 0.018" rpy="0 0 0"/>
      <geometry>
        <box size="0.022 0.016 0.036"/>
      </geometry>
    </collision>
    <visual name="pad">
      <origin xyz="0 -0.0076 0.04525" rpy="0 0 0"/>
      <geometry>
        <box size="0.0175 0.0152 0.0185"/>
      </geometry>
      <material name="panda_rubber"/>
    </visual>
    <collision name="pad">
      <origin xyz="0 -0.0076 0.04525" rpy="0 0 0"/>
      <geometry>
        <box size="0.0175 0.0152 0.0185"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.0107693 0.0256222" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="3.900414e-06" ixy="0" ixz="0" iyy="4.073484e-06" iyz="-3.623508e-07" izz="9.126321e-07"/>
    </inertial>
  </link>

  <!--
    Finger effort: 100 N as in current franka_description releases; older releases used
    20 N. velocity 0.2 m/s as in franka_description.
  -->
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="100" velocity="0.2"/>
    <dynamics damping="0.3"/>
  </joint>

  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.04" effort="100" velocity="0.2"/>
    <dynamics damping="0.3"/>
    <mimic joint="panda_finger_joint1"/>
  </joint>

  <!-- ============================== frames ============================== -->
  <!-- TCP: the point between the finger pads, 0.1034 m along the approach axis -->
  <link name="panda_hand_tcp">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1.666667e-08" ixy="0" ixz="0" iyy="1.666667e-08" iyz="0" izz="1.666667e-08"/>
    </inertial>
  </link>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>

  <!--
    Project grasp convention frame (+z approach, +x closing axis): panda_hand rotated by
    +90 deg about z. Its x axis equals the y axis of panda_hand.
  -->
  <link name="panda_grasp_frame">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1.666667e-08" ixy="0" ixz="0" iyy="1.666667e-08" iyz="0" izz="1.666667e-08"/>
    </inertial>
  </link>
  <joint name="panda_grasp_frame_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_grasp_frame"/>
    <origin xyz="0 0 0" rpy="0 0 1.5707963267948966"/>
  </joint>

</robot>
