<!-- Broker policies (fogslam_ros::PolicyPlugin), chosen by name in the edge's parameters. -->
<library path="lib/libfogslam_ros_policies">
  <class name="fogslam_offload/StaticRobot" type="fogslam_ros::StaticRobotPolicy"
         base_class_type="fogslam_ros::PolicyPlugin">
    <description>Every particle on the robot tier(s).</description>
  </class>
  <class name="fogslam_offload/StaticEdge" type="fogslam_ros::StaticEdgePolicy"
         base_class_type="fogslam_ros::PolicyPlugin">
    <description>Every particle on the edge tier(s), split optimally among them.</description>
  </class>
  <class name="fogslam_offload/StaticCloud" type="fogslam_ros::StaticCloudPolicy"
         base_class_type="fogslam_ros::PolicyPlugin">
    <description>Every particle on the cloud tier(s), split optimally among them.</description>
  </class>
  <class name="fogslam_offload/Ilp" type="fogslam_ros::IlpPolicy"
         base_class_type="fogslam_ros::PolicyPlugin">
    <description>The exact branch-and-bound solver over all tiers (migration-aware).</description>
  </class>
</library>
