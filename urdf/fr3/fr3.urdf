<?xml version="1.0" ?>
<!-- The Franka Research 3 (FR3): franky-sim 1.0.4's assets/fr3.urdf (Apache-2.0, see NOTICE),
     its <visual> elements, the accelerometer frames and the non-URDF <dynamics> attributes
     removed, 1 g placeholder inertials on its
     massless frames (PyBullet would make each 1 kg); collision meshes in meshes/. -->
<robot name="fr3">
  
  
  
  
  
  
  <link name="base">
      <inertial><origin xyz="0 0 0" rpy="0 0 0" /><mass value="0.001" /><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7" /></inertial></link>
  <joint name="fr3_base_joint" type="fixed">
    <parent link="base" />
    <child link="fr3_link0" />
    <origin rpy="0 0 0" xyz="0 0 0" />
  </joint>
  
  <link name="fr3_link0">
    <collision>
      <geometry>
        <mesh filename="meshes/link0_coll.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="-0.0172 0.0004 0.0745" />
      <mass value="2.3966" />
      <inertia ixx="0.009" ixy="0.0" ixz="0.002" iyy="0.0115" iyz="0.0" izz="0.0085" />
    </inertial>
  </link>
  <link name="fr3_link1">
    <collision>
      <geometry>
        <mesh filename="meshes/link1_coll.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="0.0000004128 -0.0181251324 -0.0386035970" />
      <mass value="2.9274653454" />
      <inertia ixx="0.023927316485107913" ixy="1.3317903455714081e-05" ixz="-0.00011404774918616684" iyy="0.0224821613275756" iyz="-0.0019950320628240115" izz="0.006350098258530016" />
    </inertial>
  </link>
  <joint name="fr3_joint1" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0.333" />
    <parent link="fr3_link0" />
    <child link="fr3_link1" />
    <axis xyz="0 0 1" />
    <limit effort="87.0" lower="-2.9007" upper="2.9007" velocity="2.62" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-2.9007" soft_upper_limit="2.9007" />
    <position_based_velocity_limits deceleration_limit="6.0" velocity_offset="0.652" />
    <dynamics damping="0.003" friction="0.2" />
  </joint>
  
  <link name="fr3_link2">
    <collision>
      <geometry>
        <mesh filename="meshes/link2_coll.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="0.0031828864 -0.0743221644 0.0088146084" />
      <mass value="2.9355370338" />
      <inertia ixx="0.041938946257609425" ixy="0.00020257331521090626" ixz="0.004077784227179924" iyy="0.02514514885014724" iyz="-0.0042252158006570156" izz="0.06170214472888839" />
    </inertial>
  </link>
  <joint name="fr3_joint2" type="revolute">
    <origin rpy="-1.570796326794897 0 0" xyz="0 0 0" />
    <parent link="fr3_link1" />
    <child link="fr3_link2" />
    <axis xyz="0 0 1" />
    <limit effort="87.0" lower="-1.8361" upper="1.8361" velocity="2.62" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-1.8361" soft_upper_limit="1.8361" />
    <position_based_velocity_limits deceleration_limit="2.585" velocity_offset="0.25" />
    <dynamics damping="0.003" friction="0.2" />
  </joint>
  
  <link name="fr3_link3">
    <collision>
      <geometry>
        <mesh filename="meshes/link3_coll.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="0.0407015686 -0.0048200565 -0.0289730823" />
      <mass value="2.2449013699" />
      <inertia ixx="0.02410142547240885" ixy="0.002404694559042109" ixz="-0.002856269270114313" iyy="0.01974053266708178" iyz="-0.002104212683891874" izz="0.019044494482244823" />
    </inertial>
  </link>
  <joint name="fr3_joint3" type="revolute">
    <origin rpy="1.570796326794897 0 0" xyz="0 -0.316 0" />
    <parent link="fr3_link2" />
    <child link="fr3_link3" />
    <axis xyz="0 0 1" />
    <limit effort="87.0" lower="-2.9007" upper="2.9007" velocity="2.62" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-2.9007" soft_upper_limit="2.9007" />
    <position_based_velocity_limits deceleration_limit="3.5" velocity_offset="0.2005" />
    <dynamics damping="0.003" friction="0.2" />
  </joint>
  
  <link name="fr3_link4">
    <collision>
      <geometry>
        <mesh filename="meshes/link4_coll.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="-0.0459100965 0.0630492960 -0.0085187868" />
      <mass value="2.6155955791" />
      <inertia ixx="0.03452998321913202" ixy="0.01322552265982813" ixz="0.01015142998484113" iyy="0.028881621933049058" iyz="-0.0009762833870704552" izz="0.04125471171146641" />
    </inertial>
  </link>
  <joint name="fr3_joint4" type="revolute">
    <origin rpy="1.570796326794897 0 0" xyz="0.0825 0 0" />
    <parent link="fr3_link3" />
    <child link="fr3_link4" />
    <axis xyz="0 0 1" />
    <limit effort="87.0" lower="-3.077" upper="-0.1169" velocity="2.62" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-3.077" soft_upper_limit="-0.1169" />
    <position_based_velocity_limits deceleration_limit="4.0" velocity_offset="0.3542" />
    <dynamics damping="0.003" friction="0.2" />
  </joint>
  
  <link name="fr3_link5">
    <collision>
      <geometry>
        <mesh filename="meshes/link5_coll.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="-0.0016039605 0.0292536262 -0.0972965990" />
      <mass value="2.3271207594" />
      <inertia ixx="0.051610278463662895" ixy="-0.005715173387783472" ixz="-0.0035673167625872135" iyy="0.04787729713371481" iyz="0.010673985108535986" izz="0.016423625579357254" />
    </inertial>
  </link>
  <joint name="fr3_joint5" type="revolute">
    <origin rpy="-1.570796326794897 0 0" xyz="-0.0825 0.384 0" />
    <parent link="fr3_link4" />
    <child link="fr3_link5" />
    <axis xyz="0 0 1" />
    <limit effort="12.0" lower="-2.8763" upper="2.8763" velocity="5.26" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-2.8763" soft_upper_limit="2.8763" />
    <position_based_velocity_limits deceleration_limit="17.0" velocity_offset="0.5738" />
    <dynamics damping="0.003" friction="0.2" />
  </joint>
  
  <link name="fr3_link6">
    <collision>
      <geometry>
        <mesh filename="meshes/link6_coll.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="0.0597131221 -0.0410294666 -0.0101692726" />
      <mass value="1.8170376524" />
      <inertia ixx="0.005412333594383447" ixy="0.006193456360285834" ixz="0.0014219289306117652" iyy="0.014058329545509979" iyz="-0.0013140753741120031" izz="0.016080817924212554" />
    </inertial>
  </link>
  <joint name="fr3_joint6" type="revolute">
    <origin rpy="1.570796326794897 0 0" xyz="0 0 0" />
    <parent link="fr3_link5" />
    <child link="fr3_link6" />
    <axis xyz="0 0 1" />
    <limit effort="12.0" lower="0.4398" upper="4.6216" velocity="4.18" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="0.4398" soft_upper_limit="4.6216" />
    <position_based_velocity_limits deceleration_limit="5.5" velocity_offset="0.4885" />
    <dynamics damping="0.003" friction="0.2" />
  </joint>
  
  <link name="fr3_link7">
    <collision>
      <geometry>
        <mesh filename="meshes/link7_coll.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="0.0045225817 0.0086261921 -0.0161633251" />
      <mass value="0.6271432862" />
      <inertia ixx="0.00021092389150104718" ixy="-2.433299114461931e-05" ixz="4.564480393778983e-05" iyy="0.00017718568002411474" iyz="8.744070223226438e-05" izz="5.993190599659971e-05" />
    </inertial>
  </link>
  <joint name="fr3_joint7" type="revolute">
    <origin rpy="1.570796326794897 0 0" xyz="0.088 0 0" />
    <parent link="fr3_link6" />
    <child link="fr3_link7" />
    <axis xyz="0 0 1" />
    <limit effort="12.0" lower="-3.0508" upper="3.0508" velocity="5.26" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-3.0508" soft_upper_limit="3.0508" />
    <position_based_velocity_limits deceleration_limit="17.0" velocity_offset="0.4592" />
    <dynamics damping="0.003" friction="0.2" />
  </joint>
  <link name="fr3_link8"><inertial><origin xyz="0 0 0" rpy="0 0 0" /><mass value="0.001" /><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7" /></inertial></link>
  <joint name="fr3_joint8" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.107" />
    <parent link="fr3_link7" />
    <child link="fr3_link8" />
  </joint>
  <joint name="fr3_hand_joint" type="fixed">
    <parent link="fr3_link8" />
    <child link="fr3_hand" />
    <origin rpy="0 0 -0.7853981633974483" xyz="0 0 0" />
  </joint>
  
  <link name="fr3_hand">
    <collision>
      <geometry>
        <mesh filename="meshes/hand_coll.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="-0.0000376 0.0119128 0.0207260" />
      <mass value="0.6544" />
      <inertia ixx="0.00186" ixy="0.0" ixz="0.0" iyy="0.0003" iyz="-2e-05" izz="0.00174" />
    </inertial>
  </link>
  
  <link name="fr3_hand_tcp"><inertial><origin xyz="0 0 0" rpy="0 0 0" /><mass value="0.001" /><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7" /></inertial></link>
  <joint name="fr3_hand_tcp_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.1034" />
    <parent link="fr3_hand" />
    <child link="fr3_hand_tcp" />
  </joint>
  <link name="fr3_leftfinger">
    <collision>
      <origin rpy="0 0 0" xyz="0 18.5e-3 11e-3" />
      <geometry>
        <box size="22e-3 15e-3 20e-3" />
      </geometry>
    </collision>
    
    <collision>
      <origin rpy="0 0 0" xyz="0 6.8e-3 2.2e-3" />
      <geometry>
        <box size="22e-3 8.8e-3 3.8e-3" />
      </geometry>
    </collision>
    
    <collision>
      <origin rpy="0.5235987755982988 0 0" xyz="0 15.9e-3 28.35e-3" />
      <geometry>
        <box size="17.5e-3 7e-3 23.5e-3" />
      </geometry>
    </collision>
    
    <collision>
      <origin rpy="0 0 0" xyz="0 7.58e-3 45.25e-3" />
      <geometry>
        <box size="17.5e-3 15.2e-3 18.5e-3" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.0152850 0.0219675" />
      <mass value="0.0291" />
      <inertia ixx="8.49e-06" ixy="0.0" ixz="0.0" iyy="8.53e-06" iyz="-1.06e-06" izz="1.77e-06" />
    </inertial>
  </link>
  <link name="fr3_rightfinger">
    <collision>
      <origin rpy="0 0 0" xyz="0 18.5e-3 11e-3" />
      <geometry>
        <box size="22e-3 15e-3 20e-3" />
      </geometry>
    </collision>
    
    <collision>
      <origin rpy="0 0 0" xyz="0 6.8e-3 2.2e-3" />
      <geometry>
        <box size="22e-3 8.8e-3 3.8e-3" />
      </geometry>
    </collision>
    
    <collision>
      <origin rpy="-0.5235987755982988 0 3.141592653589793" xyz="0 15.9e-3 28.35e-3" />
      <geometry>
        <box size="17.5e-3 7e-3 23.5e-3" />
      </geometry>
    </collision>
    
    <collision>
      <origin rpy="0 0 0" xyz="0 7.58e-3 45.25e-3" />
      <geometry>
        <box size="17.5e-3 15.2e-3 18.5e-3" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.0152850 0.0219675" />
      <mass value="0.0291" />
      <inertia ixx="8.49e-06" ixy="0.0" ixz="0.0" iyy="8.53e-06" iyz="-1.06e-06" izz="1.77e-06" />
    </inertial>
  </link>
  <joint name="fr3_finger_joint1" type="prismatic">
    <parent link="fr3_hand" />
    <child link="fr3_leftfinger" />
    <origin rpy="0 0 0" xyz="0 0 0.0584" />
    <axis xyz="0 1 0" />
    <limit effort="100" lower="0.0" upper="0.04" velocity="0.2" />
    <dynamics damping="0.3" />
  </joint>
  <joint name="fr3_finger_joint2" type="prismatic">
    <parent link="fr3_hand" />
    <child link="fr3_rightfinger" />
    <origin rpy="0 0 3.141592653589793" xyz="0 0 0.0584" />
    <axis xyz="0 1 0" />
    <limit effort="100" lower="0.0" upper="0.04" velocity="0.2" />
    <mimic joint="fr3_finger_joint1" />
    <dynamics damping="0.3" />
  </joint>
</robot>
