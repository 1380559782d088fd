<!-- The robot tier on the robot (its own ROS master): subscribes scan + odometry (tf
     odom -> base_link, or odom with odom_source: topic), sends the scans that pass the
     motion gate to the edge over LCM, steps the particles the broker gives it and
     publishes the whole filter's pose (pose), tf map -> odom, and map when it holds the
     best particle. url and key (key_file) must match the edge's.
     roslaunch fogslam_ros robot.launch url:='udpm://239.255.76.67:7667?ttl=1' key_file:=KEYFILE
     roslaunch fogslam_ros robot.launch bag:=FILE.bag   (replays a bag into scan, /tf)
     roslaunch fogslam_ros robot.launch log:=FILE.clf   (the tier reads a CARMEN log) -->
<launch>
  <arg name="bag" default=""/>
  <arg name="log" default=""/>
  <arg name="rate" default="1.0"/>
  <arg name="topics" default="scan /scan /tf /tf_static"/>
  <arg name="config" default="$(find fogslam_ros)/launch/config/robot.yaml"/>
  <arg name="filter_config" default="$(find fogslam_rbpf)/config/intel.ini"/>
  <arg name="seed" default="1"/>
  <arg name="url" default="udpm://239.255.76.67:7690?ttl=1"/>
  <arg name="key_file"/>  <!-- the run's HMAC key: a file of mode 0600, yours -->
  <arg name="threads" default="1"/>

  <param name="use_sim_time" value="true" if="$(eval bag != '')"/>
  <rosparam command="load" file="$(arg config)" ns="robot_tier"/>
  <node pkg="fogslam_ros" type="robot_tier_node" name="robot_tier" output="screen" required="true">
    <param name="tier/log" value="$(arg log)"/>
    <param name="tier/filter_config" value="$(arg filter_config)"/>
    <param name="tier/seed" value="$(arg seed)"/>
    <param name="tier/url" value="$(arg url)"/>
    <param name="tier/key_file" value="$(arg key_file)"/>
    <param name="tier/threads" value="$(arg threads)"/>
  </node>
  <node pkg="rosbag" type="play" name="player" output="screen" if="$(eval bag != '')"
        args="--clock --quiet --wait-for-subscribers -r $(arg rate) $(arg bag) --topics $(arg topics)"/>
</launch>
