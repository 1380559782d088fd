<!-- The tiers as nodelets: `nodelet load fogslam_ros/RobotTierNodelet MANAGER`, ... -->
<library path="lib/libfogslam_ros_nodelets">
  <class name="fogslam_ros/RobotTierNodelet" type="fogslam_ros::RobotTierNodelet"
         base_class_type="nodelet::Nodelet">
    <description>The robot tier: scan + odometry in, LCM to the edge, map/pose/tf out.</description>
  </class>
  <class name="fogslam_ros/EdgeTierNodelet" type="fogslam_ros::EdgeTierNodelet"
         base_class_type="nodelet::Nodelet">
    <description>The edge tier: coordinator and broker; the whole filter's map/pose/tf.</description>
  </class>
  <class name="fogslam_ros/CloudTierNodelet" type="fogslam_ros::CloudTierNodelet"
         base_class_type="nodelet::Nodelet">
    <description>A cloud tier: steps the particles the broker gives it.</description>
  </class>
</library>
