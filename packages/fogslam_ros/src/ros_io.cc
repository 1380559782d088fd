#include "fogslam_ros/ros_io.h"

#include <tf2/exceptions.h>

#include <algorithm>
#include <exception>

#include "fogslam_io/geometry.h"
#include "fogslam_io/map_writers.h"

namespace fogslam_ros {
namespace {

constexpr uint32_t kQueue = 50;
// The scan subscription's queue: ROS drops the oldest message silently when it is full,
// so it holds several seconds of a fast-played bag while the spinner is starved.
constexpr uint32_t kScanSubscriberQueue = 2000;

std::string StripSlash(const std::string& frame) {
  return (!frame.empty() && frame[0] == '/') ? frame.substr(1) : frame;
}

}  // namespace

ScanInput::ScanInput(ros::NodeHandle nh, const NodeOptions& options, Callback callback)
    : options_(options), callback_(std::move(callback)), listener_(buffer_) {
  scan_sub_ = nh.subscribe("scan", kScanSubscriberQueue, &ScanInput::OnScan, this);
  if (options_.odom_source == "topic") {
    odom_sub_ = nh.subscribe("odom", kQueue * 4, &ScanInput::OnOdometry, this);
  } else {
    tf_sub_ = nh.subscribe("/tf", kQueue * 4, &ScanInput::OnTf, this);
  }
  retry_timer_ = nh.createWallTimer(ros::WallDuration(0.02),
                                    [this](const ros::WallTimerEvent&) { ReleasePending(); });
}

void ScanInput::Deliver(const sensor_msgs::LaserScan& msg, const fogslam_io::Pose2D& odom,
                        const fogslam_io::Pose2D& laser_offset) {
  fogslam_io::LaserScan scan;
  try {
    scan = FromLaserScanMsg(msg, odom, laser_offset);
  } catch (const std::exception& e) {
    ++dropped_;
    ROS_ERROR_THROTTLE(5.0, "fogslam: bad LaserScan at %.6f dropped: %s", msg.header.stamp.toSec(),
                       e.what());
    return;
  }
  ++delivered_;
  callback_(scan);
}

void ScanInput::OnScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
  const uint32_t seq = msg->header.seq;
  if (any_scan_ && seq > last_seq_ + 1u) {
    missed_ += seq - last_seq_ - 1u;
    ROS_WARN_THROTTLE(5.0,
                      "fogslam: LaserScan header.seq jumped from %u to %u: %lld scans in all "
                      "never reached this node (dropped by the publisher, the network or a full "
                      "subscriber queue)",
                      last_seq_, seq, static_cast<long long>(missed_));
  }
  last_seq_ = seq;
  const bool went_back = any_scan_ && msg->header.stamp < newest_scan_stamp_;
  if (!any_scan_ || msg->header.stamp > newest_scan_stamp_) newest_scan_stamp_ = msg->header.stamp;
  any_scan_ = true;
  pending_.push_back(Pending{msg, ros::WallTime::now(), went_back});
  ReleasePending();
}

void ScanInput::OnTf(const tf2_msgs::TFMessage::ConstPtr& msg) {
  bool any = false;
  for (const geometry_msgs::TransformStamped& t : msg->transforms) {
    if (StripSlash(t.header.frame_id) != options_.odom_frame ||
        StripSlash(t.child_frame_id) != options_.base_frame) {
      continue;
    }
    const uint64_t ns = t.header.stamp.toNSec();
    tf_samples_[ns] = ToPose2D(t.transform);
    constexpr uint64_t kKeepNs = 60ull * 1000000000ull;
    while (!tf_samples_.empty() && ns > kKeepNs && tf_samples_.begin()->first < ns - kKeepNs) {
      tf_samples_.erase(tf_samples_.begin());
    }
    any = true;
  }
  if (any && !pending_.empty()) ReleasePending();
}

std::optional<fogslam_io::Pose2D> ScanInput::ExactOdomAt(const ros::Time& stamp) {
  if (options_.odom_source == "tf") {
    const auto it = tf_samples_.find(stamp.toNSec());
    if (it == tf_samples_.end()) return std::nullopt;
    return it->second;
  }
  const double t = stamp.toSec();
  auto b = std::lower_bound(samples_.begin(), samples_.end(), t,
                            [](const Sample& x, double v) { return x.t < v; });
  if (b == samples_.end() || b->t != t) return std::nullopt;
  return b->pose;
}

void ScanInput::OnOdometry(const nav_msgs::Odometry::ConstPtr& msg) {
  const auto& p = msg->pose.pose;
  geometry_msgs::Transform t;
  t.translation.x = p.position.x;
  t.translation.y = p.position.y;
  t.rotation = p.orientation;
  const Sample s{msg->header.stamp.toSec(), ToPose2D(t)};
  auto at = std::upper_bound(samples_.begin(), samples_.end(), s.t,
                             [](double v, const Sample& x) { return v < x.t; });
  samples_.insert(at, s);
  ReleasePending();
}

std::optional<fogslam_io::Pose2D> ScanInput::OdomAt(const ros::Time& stamp) {
  if (options_.odom_source == "tf") {
    // A sample at exactly the stamp, as this node's own /tf subscription saw it: the tf2
    // listener fills the buffer on its own thread and may not have it yet.
    if (auto exact = ExactOdomAt(stamp)) return exact;
    if (!buffer_.canTransform(options_.odom_frame, options_.base_frame, stamp)) return std::nullopt;
    return ToPose2D(
        buffer_.lookupTransform(options_.odom_frame, options_.base_frame, stamp).transform);
  }
  const double t = stamp.toSec();
  if (samples_.empty() || samples_.back().t < t) return std::nullopt;
  if (t <= samples_.front().t) return samples_.front().pose;
  auto b = std::lower_bound(samples_.begin(), samples_.end(), t,
                            [](const Sample& x, double v) { return x.t < v; });
  if (b->t == t) return b->pose;
  const Sample& a = *(b - 1);
  const double f = (t - a.t) / (b->t - a.t);
  return fogslam_io::Pose2D{
      a.pose.x + f * (b->pose.x - a.pose.x), a.pose.y + f * (b->pose.y - a.pose.y),
      fogslam_io::NormalizeAngle(a.pose.theta +
                                 f * fogslam_io::NormalizeAngle(b->pose.theta - a.pose.theta))};
}

void ScanInput::Flush() { ReleasePending(/*force_expiry=*/true); }

void ScanInput::ReleasePending(bool force_expiry) {
  while (!pending_.empty()) {
    const sensor_msgs::LaserScan::ConstPtr msg = pending_.front().msg;
    const std::string frame = StripSlash(msg->header.frame_id);
    std::optional<fogslam_io::Pose2D> offset;
    if (frame == options_.base_frame) {
      offset = fogslam_io::Pose2D{};
    } else if (buffer_.canTransform(options_.base_frame, frame, msg->header.stamp)) {
      offset = ToPose2D(
          buffer_.lookupTransform(options_.base_frame, frame, msg->header.stamp).transform);
    }
    const bool expired = force_expiry || (ros::WallTime::now() - pending_.front().arrived).toSec() >
                                             options_.tf_wait_s;
    std::optional<fogslam_io::Pose2D> odom;
    if (offset && pending_.front().went_back) {
      odom = ExactOdomAt(msg->header.stamp);
      if (!odom && (expired || pending_.size() >= kQueue)) {
        odom = OdomAt(msg->header.stamp);
        if (odom) {
          ++interpolated_back_;
          ROS_WARN_THROTTLE(5.0,
                            "fogslam: scan at %.6f is stamped before an earlier scan and its own "
                            "%s sample did not come within %.3f s: odometry interpolated "
                            "(%lld such scans)",
                            msg->header.stamp.toSec(),
                            (options_.odom_frame + " -> " + options_.base_frame).c_str(),
                            options_.tf_wait_s, static_cast<long long>(interpolated_back_));
        }
      } else if (!odom) {
        return;
      }
    } else if (offset) {
      odom = OdomAt(msg->header.stamp);
    }
    if (!odom) {
      if (!expired && pending_.size() < kQueue) return;
      ++dropped_;
      const std::string wait = force_expiry ? "by the end of the input"
                                            : "within " + std::to_string(options_.tf_wait_s) + " s";
      ROS_WARN_THROTTLE(5.0, "fogslam: scan at %.6f dropped: no %s at its stamp %s",
                        msg->header.stamp.toSec(),
                        offset ? (options_.odom_frame + " -> " + options_.base_frame).c_str()
                               : (options_.base_frame + " -> " + frame).c_str(),
                        wait.c_str());
      pending_.pop_front();
      continue;
    }
    pending_.pop_front();
    if (options_.odom_source == "topic") {
      // Keep one sample at or before stamps up to tf_wait_s older than this one.
      const double t = msg->header.stamp.toSec();
      while (samples_.size() > 2 && samples_[1].t <= t - options_.tf_wait_s) samples_.pop_front();
    }
    Deliver(*msg, *odom, *offset);
  }
}

SlamOutput::SlamOutput(ros::NodeHandle nh, ros::NodeHandle private_nh, const NodeOptions& options)
    : options_(options) {
  map_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("map", 1, /*latch=*/true);
  metadata_pub_ = nh.advertise<nav_msgs::MapMetaData>("map_metadata", 1, /*latch=*/true);
  pose_pub_ = nh.advertise<geometry_msgs::PoseWithCovarianceStamped>("pose", 10);
  save_map_srv_ = private_nh.advertiseService("save_map", &SlamOutput::OnSaveMap, this);
  if (options_.publish_tf && options_.transform_publish_period_s > 0.0) {
    transform_timer_ = nh.createTimer(ros::Duration(options_.transform_publish_period_s),
                                      &SlamOutput::OnTransformTimer, this);
  }
}

void SlamOutput::UpdatePose(const PoseEstimate& estimate, const fogslam_io::Pose2D& odom,
                            const ros::Time& stamp) {
  pose_pub_.publish(ToPoseWithCovariance(estimate, options_.map_frame, stamp));
  std::lock_guard<std::mutex> lock(mutex_);
  map_to_odom_ = MapToOdom(estimate.mean, odom);
  transform_stamp_ = stamp;
  have_transform_ = true;
  if (options_.publish_tf) SendTransform(stamp);
}

void SlamOutput::SendTransform(const ros::Time& stamp) {
  const ros::Time at = stamp + ros::Duration(options_.transform_tolerance_s);
  // tf2 listeners warn about (and ignore) a transform repeated at the same stamp: with
  // simulated time the clock can stand still between rebroadcasts.
  if (have_sent_ && at <= last_sent_) return;
  have_sent_ = true;
  last_sent_ = at;
  broadcaster_.sendTransform(
      ToTransform(map_to_odom_, options_.map_frame, options_.odom_frame, at));
}

void SlamOutput::OnTransformTimer(const ros::TimerEvent&) {
  std::lock_guard<std::mutex> lock(mutex_);
  // Rebroadcast the newest map -> odom, stamped now (it holds until the next update).
  if (have_transform_) SendTransform(std::max(ros::Time::now(), transform_stamp_));
}

bool SlamOutput::UpdateMap(const mrpt::maps::COccupancyGridMap2D& grid, const ros::Time& stamp,
                           bool force) {
  std::lock_guard<std::mutex> lock(mutex_);
  map_ = grid;
  const bool first = !have_map_;
  have_map_ = true;
  const ros::WallTime now = ros::WallTime::now();
  if (!force && !first && (now - last_map_publish_).toSec() < options_.map_publish_period_s) {
    return false;
  }
  last_map_publish_ = now;
  const nav_msgs::OccupancyGrid msg = ToOccupancyGrid(map_, options_.map_frame, stamp);
  map_pub_.publish(msg);
  metadata_pub_.publish(msg.info);
  return true;
}

bool SlamOutput::OnSaveMap(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!have_map_) {
    response.success = false;
    response.message = "no map yet";
    return true;
  }
  const std::string& stem = options_.save_map_stem;
  try {
    fogslam_io::WriteMapPgmYaml(map_, stem);
    fogslam_io::WriteOctomapBt(map_, stem + ".bt");
    response.success = true;
    response.message = "wrote " + stem + ".pgm, " + stem + ".yaml, " + stem + ".bt";
    ROS_INFO("fogslam: %s", response.message.c_str());
  } catch (const std::exception& e) {
    response.success = false;
    response.message = e.what();
    ROS_ERROR("fogslam: ~save_map failed: %s", e.what());
  }
  return true;
}

}  // namespace fogslam_ros
