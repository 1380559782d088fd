<!-- A cloud tier (its own ROS master, or none of the robot's business): steps the
     particles the broker gives it; ROS only for its parameters and rosconsole. Its url
     is the edge-cloud bus (the edge's url, or its cloud_url when it bridges two).
     roslaunch fogslam_ros cloud.launch worker_id:=cloud-2 -->
<launch>
  <arg name="config" default="$(find fogslam_ros)/launch/config/cloud.yaml"/>
  <arg name="filter_config" default="$(find fogslam_rbpf)/config/intel.ini"/>
  <arg name="seed" default="1"/>
  <arg name="url" default="udpm://239.255.76.67:7690?ttl=1"/>
  <arg name="key_file"/>  <!-- the run's HMAC key: a file of mode 0600, yours -->
  <arg name="worker_id" default="cloud-1"/>
  <arg name="threads" default="1"/>

  <rosparam command="load" file="$(arg config)" ns="cloud_tier"/>
  <node pkg="fogslam_ros" type="cloud_tier_node" name="cloud_tier" output="screen" required="true">
    <param name="tier/worker_id" value="$(arg worker_id)"/>
    <param name="tier/filter_config" value="$(arg filter_config)"/>
    <param name="tier/seed" value="$(arg seed)"/>
    <param name="tier/url" value="$(arg url)"/>
    <param name="tier/key_file" value="$(arg key_file)"/>
    <param name="tier/threads" value="$(arg threads)"/>
  </node>
</launch>
