// ROS 1 bag reader (rosbag C++ API), streaming through a rosbag::View in time order.
//
// Scans are sensor_msgs/LaserScan on ReaderOptions::scan_topic. The robot's odometry
// at a scan's header stamp is interpolated (linearly in x, y; along the shorter arc in
// theta) between the samples before and after it, taken from nav_msgs/Odometry on
// odom_topic when the bag has that topic, else from /tf transforms odom_frame ->
// base_frame. Scans stamped before the first or after the last sample get that
// sample's pose (no extrapolation). A scan is therefore held back until a sample at or
// after its stamp has been read (or the bag ends): only those scans and the samples of
// the last kKeepS seconds are kept in memory (a scan recorded more than kKeepS after
// its stamp gets the oldest kept pose).
//
// The laser offset is the base_frame -> scan frame_id transform from /tf_static (or
// /tf), when one was seen before the scan; the identity when the scan's frame is the
// base frame or no such transform exists. max_range_m: ReaderOptions::max_range_m when
// > 0, else the message's range_max. Beams outside [range_min, max_range) are no return.
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/LaserScan.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "fogslam_io/geometry.h"
#include "fogslam_io/log_reader.h"
#include "readers.h"

namespace fogslam_io {
namespace {

std::string Absolute(const std::string& name) {
  return (!name.empty() && name[0] == '/') ? name : "/" + name;
}

std::string StripSlash(const std::string& frame) {
  return (!frame.empty() && frame[0] == '/') ? frame.substr(1) : frame;
}

double Yaw(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

// How far back in time odometry samples are kept for scans that arrive late.
constexpr double kKeepS = 5.0;

struct Sample {
  double t = 0.0;
  Pose2D pose;
};

class BagReader final : public LogReaderInterface {
 public:
  BagReader(const std::string& path, const ReaderOptions& options)
      : path_(path), options_(options) {
    info_.format = "bag";
    if (options_.max_range_m > 0.0) {
      info_.max_range_m = options_.max_range_m;
      info_.max_range_source = MaxRangeSource::kOption;
    }
    try {
      bag_.open(path, rosbag::bagmode::Read);
    } catch (const std::exception& e) {
      throw LogError(path, 0, std::string("cannot open bag: ") + e.what());
    }
    scan_topic_ = Absolute(options_.scan_topic);
    std::set<std::string> topics;
    {
      rosbag::View all(bag_);
      for (const rosbag::ConnectionInfo* c : all.getConnections()) {
        topics.insert(Absolute(c->topic));
      }
    }
    if (topics.count(scan_topic_) == 0) {
      throw LogError(path, 0, "no topic '" + scan_topic_ + "' in the bag");
    }
    use_odom_topic_ =
        !options_.odom_topic.empty() && topics.count(Absolute(options_.odom_topic)) > 0;
    if (!use_odom_topic_ && topics.count("/tf") == 0) {
      throw LogError(
          path, 0,
          "no odometry: neither '" + Absolute(options_.odom_topic) + "' nor /tf in the bag");
    }
    std::vector<std::string> wanted = {
        scan_topic_, scan_topic_.substr(1), "/tf", "/tf_static", "tf", "tf_static"};
    if (use_odom_topic_) {
      wanted.push_back(Absolute(options_.odom_topic));
      wanted.push_back(Absolute(options_.odom_topic).substr(1));
    }
    view_ = std::make_unique<rosbag::View>(bag_, rosbag::TopicQuery(wanted));
    it_ = view_->begin();
  }

  bool Next(LaserScan* scan) override {
    while (true) {
      if (!pending_.empty() &&
          (done_ || (!samples_.empty() && samples_.back().t >= pending_.front().ipc_timestamp))) {
        if (samples_.empty() && !have_any_sample_) {
          throw LogError(path_, 0, "no odometry sample for scan " + pending_.front().source);
        }
        *scan = std::move(pending_.front());
        pending_.pop_front();
        scan->odom = OdomAt(scan->ipc_timestamp);
        return true;
      }
      if (done_) return false;
      if (it_ == view_->end()) {
        done_ = true;
        continue;
      }
      Handle(*it_);
      ++it_;
      ++index_;
    }
  }

  const LogInfo& info() const override { return info_; }

 private:
  void Handle(const rosbag::MessageInstance& m) {
    const std::string topic = Absolute(m.getTopic());
    try {
      if (topic == scan_topic_) {
        auto msg = m.instantiate<sensor_msgs::LaserScan>();
        if (!msg) Fail("'" + topic + "' is not sensor_msgs/LaserScan");
        HandleScan(*msg);
      } else if (topic == "/tf" || topic == "/tf_static") {
        auto msg = m.instantiate<tf2_msgs::TFMessage>();
        if (!msg) Fail("'" + topic + "' is not tf2_msgs/TFMessage");
        for (const auto& t : msg->transforms) HandleTransform(t);
      } else if (use_odom_topic_) {
        auto msg = m.instantiate<nav_msgs::Odometry>();
        if (!msg) Fail("'" + topic + "' is not nav_msgs/Odometry");
        const auto& p = msg->pose.pose;
        AddSample(msg->header.stamp.toSec(),
                  Pose2D{p.position.x, p.position.y, NormalizeAngle(Yaw(p.orientation))});
      }
    } catch (const LogError&) {
      throw;
    } catch (const std::exception& e) {
      Fail(std::string("cannot decode message on '") + topic + "': " + e.what());
    }
  }

  [[noreturn]] void Fail(const std::string& what) const {
    throw LogError(path_, 0, "message #" + std::to_string(index_) + ": " + what);
  }

  void HandleTransform(const geometry_msgs::TransformStamped& t) {
    const std::string parent = StripSlash(t.header.frame_id);
    const std::string child = StripSlash(t.child_frame_id);
    const Pose2D pose{t.transform.translation.x, t.transform.translation.y,
                      NormalizeAngle(Yaw(t.transform.rotation))};
    if (!use_odom_topic_ && parent == options_.odom_frame && child == options_.base_frame) {
      AddSample(t.header.stamp.toSec(), pose);
    } else if (parent == options_.base_frame) {
      base_to_child_[child] = pose;
    }
  }

  void AddSample(double t, const Pose2D& pose) {
    if (!std::isfinite(t) || !std::isfinite(pose.x) || !std::isfinite(pose.y) ||
        !std::isfinite(pose.theta)) {
      Fail("odometry sample is not finite");
    }
    // Stamps may go back (CARMEN ipc_timestamps do, by up to 0.9 s on intel): keep the
    // samples sorted by time so that a scan stamped like its sample gets exactly it.
    auto at = std::upper_bound(samples_.begin(), samples_.end(), t,
                               [](double v, const Sample& s) { return v < s.t; });
    samples_.insert(at, Sample{t, pose});
    have_any_sample_ = true;
    ++info_.odometry_readings;
    if (options_.on_odometry) options_.on_odometry(OdometryReading{t, pose});
    // Keep what a pending scan, or one recorded late (stamped up to kKeepS before the
    // newest sample), can still need: the newest sample at or before that time and
    // everything after it.
    double oldest = t - kKeepS;
    if (!pending_.empty()) oldest = std::min(oldest, pending_.front().ipc_timestamp);
    while (samples_.size() > 2 && samples_[1].t <= oldest) samples_.pop_front();
  }

  Pose2D OdomAt(double t) const {
    if (t <= samples_.front().t) return samples_.front().pose;
    if (t >= samples_.back().t) return samples_.back().pose;
    for (size_t i = 1; i < samples_.size(); ++i) {
      if (samples_[i].t < t) continue;
      if (samples_[i].t == t) return samples_[i].pose;
      const Sample& a = samples_[i - 1];
      const Sample& b = samples_[i];
      const double span = b.t - a.t;
      const double f = span > 0.0 ? (t - a.t) / span : 1.0;
      return Pose2D{a.pose.x + f * (b.pose.x - a.pose.x), a.pose.y + f * (b.pose.y - a.pose.y),
                    NormalizeAngle(a.pose.theta + f * NormalizeAngle(b.pose.theta - a.pose.theta))};
    }
    return samples_.back().pose;
  }

  void HandleScan(const sensor_msgs::LaserScan& msg) {
    LaserScan scan;
    scan.ipc_timestamp = msg.header.stamp.toSec();
    scan.angle_min_rad = msg.angle_min;
    scan.angle_increment_rad = msg.angle_increment;
    if (options_.max_range_m > 0.0) {
      scan.max_range_m = options_.max_range_m;
    } else {
      scan.max_range_m = msg.range_max;
      info_.max_range_m = msg.range_max;
      info_.max_range_source = MaxRangeSource::kLog;
    }
    if (!(scan.max_range_m > 0.0)) Fail("LaserScan range_max must be > 0");
    if (msg.ranges.size() < 2) Fail("LaserScan with fewer than 2 ranges");
    scan.ranges_m.assign(msg.ranges.begin(), msg.ranges.end());
    MarkNoReturns(&scan);
    for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
      if (scan.ranges_m[i] < msg.range_min) scan.valid[i] = 0;
    }
    const std::string frame = StripSlash(msg.header.frame_id);
    const auto offset = base_to_child_.find(frame);
    if (offset != base_to_child_.end()) {
      scan.laser_offset = offset->second;
      info_.has_front_laser_offset = true;
    }
    if (info_.front_laser_max_m <= 0.0) {
      info_.front_laser_max_m = msg.range_max;
      info_.front_laser_offset = scan.laser_offset;
    }
    scan.source = path_ + "#" + std::to_string(index_);
    pending_.push_back(std::move(scan));
  }

  std::string path_;
  ReaderOptions options_;
  rosbag::Bag bag_;
  std::unique_ptr<rosbag::View> view_;
  rosbag::View::iterator it_;
  std::string scan_topic_;
  bool use_odom_topic_ = false;
  bool done_ = false;
  bool have_any_sample_ = false;
  long index_ = 0;
  LogInfo info_;
  std::deque<LaserScan> pending_;
  std::deque<Sample> samples_;
  std::map<std::string, Pose2D> base_to_child_;
};

}  // namespace

std::unique_ptr<LogReaderInterface> OpenBag(const std::string& path, const ReaderOptions& options) {
  return std::make_unique<BagReader>(path, options);
}

}  // namespace fogslam_io
