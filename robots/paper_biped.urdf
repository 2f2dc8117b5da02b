<?xml version="1.0"?>
<robot name="paper_biped">
  <link name="trunk">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0" />
      <mass value="60.0" />
      <inertia ixx="0.6920000000000001" ixy="0.0" ixz="0.0" iyy="0.65" iyz="0.0" izz="0.442" />
    </inertial>
    <visual name="trunk_visual">
      <geometry>
        <box size="0.2 0.22 0.3" />
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0" />
      <material name="grey" />
    </visual>
  </link>
  <link name="trunk_com" />
  <link name="left_hip_yaw_link" />
  <link name="left_hip_roll_link" />
  <link name="left_thigh">
    <visual name="left_thigh_visual">
      <geometry>
        <cylinder radius="0.025" length="0.3" />
      </geometry>
      <origin xyz="0.0 0.0 -0.15" rpy="0.0 -0.0 0.0" />
      <material name="blue" />
    </visual>
  </link>
  <link name="left_shank">
    <visual name="left_shank_visual">
      <geometry>
        <cylinder radius="0.025" length="0.3" />
      </geometry>
      <origin xyz="0.0 0.0 -0.15" rpy="0.0 -0.0 0.0" />
      <material name="blue" />
    </visual>
  </link>
  <link name="left_ankle_pitch_link" />
  <link name="left_foot">
    <visual name="left_foot_visual">
      <geometry>
        <box size="0.2 0.1 0.02" />
      </geometry>
      <origin xyz="0.0 0.0 -0.04" rpy="0.0 -0.0 0.0" />
      <material name="dark" />
    </visual>
  </link>
  <link name="left_sole" />
  <link name="right_hip_yaw_link" />
  <link name="right_hip_roll_link" />
  <link name="right_thigh">
    <visual name="right_thigh_visual">
      <geometry>
        <cylinder radius="0.025" length="0.3" />
      </geometry>
      <origin xyz="0.0 0.0 -0.15" rpy="0.0 -0.0 0.0" />
      <material name="blue" />
    </visual>
  </link>
  <link name="right_shank">
    <visual name="right_shank_visual">
      <geometry>
        <cylinder radius="0.025" length="0.3" />
      </geometry>
      <origin xyz="0.0 0.0 -0.15" rpy="0.0 -0.0 0.0" />
      <material name="blue" />
    </visual>
  </link>
  <link name="right_ankle_pitch_link" />
  <link name="right_foot">
    <visual name="right_foot_visual">
      <geometry>
        <box size="0.2 0.1 0.02" />
      </geometry>
      <origin xyz="0.0 0.0 -0.04" rpy="0.0 -0.0 0.0" />
      <material name="dark" />
    </visual>
  </link>
  <link name="right_sole" />
  <joint name="trunk_com_joint" type="fixed">
    <parent link="trunk" />
    <child link="trunk_com" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0" />
  </joint>
  <joint name="left_hip_yaw" type="revolute">
    <parent link="trunk" />
    <child link="left_hip_yaw_link" />
    <origin xyz="0.0 0.06 -0.2" rpy="0.0 -0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10000.0" velocity="1000.0" lower="-0.7853981633974483" upper="0.7853981633974483" />
  </joint>
  <joint name="left_hip_roll" type="revolute">
    <parent link="left_hip_yaw_link" />
    <child link="left_hip_roll_link" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0" />
    <axis xyz="1.0 0.0 0.0" />
    <limit effort="10000.0" velocity="1000.0" lower="-0.5235987755982988" upper="0.7853981633974483" />
  </joint>
  <joint name="left_hip_pitch" type="revolute">
    <parent link="left_hip_roll_link" />
    <child link="left_thigh" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="10000.0" velocity="1000.0" lower="-2.0943951023931953" upper="0.5235987755982988" />
  </joint>
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh" />
    <child link="left_shank" />
    <origin xyz="0.0 0.0 -0.3" rpy="0.0 -0.0 0.0" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="10000.0" velocity="1000.0" lower="0.0" upper="2.6179938779914944" />
  </joint>
  <joint name="left_ankle_pitch" type="revolute">
    <parent link="left_shank" />
    <child link="left_ankle_pitch_link" />
    <origin xyz="0.0 0.0 -0.3" rpy="0.0 -0.0 0.0" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="10000.0" velocity="1000.0" lower="-1.3089969389957472" upper="0.767944870877505" />
  </joint>
  <joint name="left_ankle_roll" type="revolute">
    <parent link="left_ankle_pitch_link" />
    <child link="left_foot" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0" />
    <axis xyz="1.0 0.0 0.0" />
    <limit effort="10000.0" velocity="1000.0" lower="-0.6108652381980153" upper="0.3490658503988659" />
  </joint>
  <joint name="left_sole_joint" type="fixed">
    <parent link="left_foot" />
    <child link="left_sole" />
    <origin xyz="0.0 0.0 -0.05" rpy="0.0 -0.0 0.0" />
  </joint>
  <joint name="right_hip_yaw" type="revolute">
    <parent link="trunk" />
    <child link="right_hip_yaw_link" />
    <origin xyz="0.0 -0.06 -0.2" rpy="0.0 -0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="10000.0" velocity="1000.0" lower="-0.7853981633974483" upper="0.7853981633974483" />
  </joint>
  <joint name="right_hip_roll" type="revolute">
    <parent link="right_hip_yaw_link" />
    <child link="right_hip_roll_link" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0" />
    <axis xyz="1.0 0.0 0.0" />
    <limit effort="10000.0" velocity="1000.0" lower="-0.7853981633974483" upper="0.5235987755982988" />
  </joint>
  <joint name="right_hip_pitch" type="revolute">
    <parent link="right_hip_roll_link" />
    <child link="right_thigh" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="10000.0" velocity="1000.0" lower="-2.0943951023931953" upper="0.5235987755982988" />
  </joint>
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh" />
    <child link="right_shank" />
    <origin xyz="0.0 0.0 -0.3" rpy="0.0 -0.0 0.0" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="10000.0" velocity="1000.0" lower="0.0" upper="2.6179938779914944" />
  </joint>
  <joint name="right_ankle_pitch" type="revolute">
    <parent link="right_shank" />
    <child link="right_ankle_pitch_link" />
    <origin xyz="0.0 0.0 -0.3" rpy="0.0 -0.0 0.0" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="10000.0" velocity="1000.0" lower="-1.3089969389957472" upper="0.767944870877505" />
  </joint>
  <joint name="right_ankle_roll" type="revolute">
    <parent link="right_ankle_pitch_link" />
    <child link="right_foot" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0" />
    <axis xyz="1.0 0.0 0.0" />
    <limit effort="10000.0" velocity="1000.0" lower="-0.3490658503988659" upper="0.6108652381980153" />
  </joint>
  <joint name="right_sole_joint" type="fixed">
    <parent link="right_foot" />
    <child link="right_sole" />
    <origin xyz="0.0 0.0 -0.05" rpy="0.0 -0.0 0.0" />
  </joint>
  <material name="grey">
    <color rgba="0.6 0.6 0.65 1.0" />
  </material>
  <material name="blue">
    <color rgba="0.2 0.35 0.8 1.0" />
  </material>
  <material name="dark">
    <color rgba="0.15 0.15 0.15 1.0" />
  </material>
</robot>
