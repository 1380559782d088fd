<!-- The edge tier on the edge server (its own ROS master): the coordinator and the
     broker (policy plugin by name), its own share of the particles; publishes the whole
     filter's map, map_metadata, pose and tf map -> odom, writes the run's outputs to
     out_dir when the robot ends the run. url and key (key_file) must match the robot's; with
     cloud_url set the edge bridges a separate edge-cloud bus (list the cloud worker ids
     in the YAML's tier/cloud_workers).
     roslaunch fogslam_ros edge.launch particles:=60 policy:=fogslam_offload/StaticEdge -->
<launch>
  <arg name="config" default="$(find fogslam_ros)/launch/config/edge.yaml"/>
  <arg name="filter_config" default="$(find fogslam_rbpf)/config/intel.ini"/>
  <arg name="particles" default="30"/>
  <arg name="seed" default="1"/>
  <arg name="policy" default="fogslam_offload/Ilp"/>
  <arg name="url" default="udpm://239.255.76.67:7690?ttl=1"/>
  <arg name="cloud_url" default=""/>
  <arg name="key_file"/>  <!-- the run's HMAC key: a file of mode 0600, yours -->
  <arg name="out_dir" default="fogslam_out"/>
  <arg name="threads" default="1"/>

  <rosparam command="load" file="$(arg config)" ns="edge_tier"/>
  <node pkg="fogslam_ros" type="edge_tier_node" name="edge_tier" output="screen" required="true">
    <param name="policy" value="$(arg policy)"/>
    <param name="tier/particles" value="$(arg particles)"/>
    <param name="tier/out_dir" value="$(arg out_dir)"/>
    <param name="tier/filter_config" value="$(arg filter_config)"/>
    <param name="tier/seed" value="$(arg seed)"/>
    <param name="tier/url" value="$(arg url)"/>
    <param name="tier/cloud_url" value="$(arg cloud_url)"/>
    <param name="tier/key_file" value="$(arg key_file)"/>
    <param name="tier/threads" value="$(arg threads)"/>
  </node>
</launch>
