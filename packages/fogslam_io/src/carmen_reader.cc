// CARMEN log reader: FLASER, ROBOTLASER1, ODOM, PARAM and '#' lines, plain or
// gzip/bzip2-compressed, read one line at a time.
//
// Frames. FLASER's `x y theta` is the laser's pose and `odom_x odom_y odom_theta` the
// robot base's pose, both in the odometry frame (CARMEN's robot module adds
// robot_frontlaser_offset to the base pose to get the laser pose). So
// LaserScan::odom = odom_*, and the laser pose in the base frame is
// Between(odom, laser). That is what the log itself says for every line; when it agrees
// with the stated offset (PARAM robot_frontlaser_offset, else zero) to within print
// precision, the stated offset is used exactly, so that one log gives one constant
// offset; otherwise the line's own is kept. The stated offset is PARAM
// robot_frontlaser_offset / _side_offset / _angular_offset (x, y, theta), zero if absent.
//
// Beam geometry. FLASER stores no field of view: 180 degrees with beam 0 at -90 degrees
// (SICK LMS), step pi/n for an even n (180 -> 1 deg, 360 -> 0.5 deg), pi/(n-1) for an
// odd n (181, 361: both ends included). A PARAM laser_front_laser_fov line (degrees, the
// name of CARMEN's laser module parameter) replaces the 180 for the FLASER lines after
// it: beam 0 at -fov/2, step fov/n or fov/(n-1) the same way. ROBOTLASER1 states start
// angle and resolution.
// (mit-killian's relations fit this 1-degree geometry better than MRPT's pi/179 spacing
// or a half-degree offset; mit-killian.ini.)
//
// Odometry lead. With ReaderOptions::odometry_lead_s > 0, each scan's odometry is
// re-timed: interpolated from the odometry poses of this and the earlier scan lines (not
// ODOM lines) at ipc_timestamp - odometry_lead_s. MIT Killian Court needs it: its laser
// rotates like its odometry did ~0.63 s (1.4 scans) earlier (mit-killian.ini).
// ipc_timestamps must then not decrease.
//
// Reversing. CARMEN's ODOM and ROBOTLASER1 lines carry the base's translational velocity
// tv with its sign. Some bases integrate the pose from the wheels' speed without it: in
// Freiburg 079 every one of the 328 ODOM steps with tv < 0 advances the pose along the
// heading (never backwards), while the laser sees the robot back away (183-185 s: the
// pose +0.77 m, the scans -0.78 m). Such a log's odometry steps taken while tv is
// negative are read as steps backwards: each step's translation, in the frame of its
// start, is negated, and the log's poses from then on are the corrected chain's.
// The first step that shows it (more than 1 cm forward while tv < -0.05 m/s) is reported
// through on_warning, naming the line; from there on every step taken while the latest tv
// is negative is turned round. The steps chain over ODOM lines (over the scan lines of a
// log without them); a scan line's pose is its offset from the latest ODOM pose, turned
// round the same way (CARMEN's scan lines repeat an ODOM pose, sometimes an older one).
// A log that records reversing correctly never shows such a step and reads unchanged.
// LogInfo::odometry_reversals counts the steps turned round.
//
// No return. max_range_m is ReaderOptions::max_range_m when > 0, else the log's
// (ROBOTLASER1's maximum_range field for that line, PARAM robot_front_laser_max for
// FLASER), else kDefaultNoReturnRangeM.
//
// A log cut off part-way (a recording that crashed) is read up to its last complete
// line: a last line without newline that does not parse, or the partial line of a
// compressed stream that ends early, is skipped with a warning naming it
// (LogInfo::cut_off_line). A malformed line anywhere else is an error naming the line and
// the field. A last line without newline that parses is an ordinary last line.
#include <charconv>
#include <cmath>
#include <deque>
#include <iostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "fogslam_io/geometry.h"
#include "fogslam_io/log_reader.h"
#include "line_source.h"
#include "readers.h"

namespace fogslam_io {
namespace {

constexpr double kOffsetSnapM = 1e-3;  // print precision is 1e-6; be generous
constexpr double kOffsetSnapRad = 1e-3;
// "Reversing": the evidence that a log's pose ignores the direction of travel, one
// odometry step of more than 1 cm forward while tv is below -0.05 m/s (a base reversing
// at 0.05 m/s moves 5 mm in a 0.1 s odometry period).
constexpr double kReversingTvMps = 0.05;
constexpr double kReversingStepM = 0.01;

void Split(std::string_view line, std::vector<std::string_view>* tokens) {
  tokens->clear();
  size_t i = 0;
  const size_t n = line.size();
  while (i < n) {
    while (i < n && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i >= n) break;
    size_t j = i;
    while (j < n && line[j] != ' ' && line[j] != '\t') ++j;
    tokens->push_back(line.substr(i, j - i));
    i = j;
  }
}

class CarmenReader final : public LogReaderInterface {
 public:
  CarmenReader(const std::string& path, const ReaderOptions& options)
      : options_(options), source_(path) {
    info_.format = "carmen";
    UpdateMaxRange();
  }

  bool Next(LaserScan* scan) override {
    if (ended_) return false;
    try {
      if (NextMessage(scan)) return true;
    } catch (const CutOffLine& cut) {
      EndCutOff(source_.line_number(), cut.what);
      return false;
    }
    if (!source_.stream_cut_off().empty()) {
      EndCutOff(source_.line_number() + 1, source_.stream_cut_off() + " here");
    }
    ended_ = true;
    return false;
  }

  const LogInfo& info() const override { return info_; }

 private:
  // Thrown by Fail() for the last line of a log that was cut off part-way; Next() turns
  // it into the end of the log and a warning.
  struct CutOffLine {
    std::string what;
  };

  void EndCutOff(long line, const std::string& what) {
    ended_ = true;
    info_.cut_off_line = line;
    Warn(source_.path() + ":" + std::to_string(line) + ": " + what +
         "; the log is read up to line " + std::to_string(line - 1));
  }

  bool NextMessage(LaserScan* scan) {
    std::string_view line;
    while (source_.NextLine(&line)) {
      if (source_.last_line_unterminated() && !source_.stream_cut_off().empty()) {
        throw CutOffLine{"the last line is cut off: " + source_.stream_cut_off()};
      }
      if (line.empty()) continue;
      if (line[0] == '#') {
        if (!seen_message_) {
          info_.header.append(line.data(), line.size());
          info_.header.push_back('\n');
        }
        continue;
      }
      Split(line, &tokens_);
      if (tokens_.empty()) continue;
      seen_message_ = true;
      const std::string_view type = tokens_[0];
      if (type == "FLASER") {
        ParseFlaser(scan);
        return true;
      }
      if (type == "ROBOTLASER1") {
        ParseRobotLaser(scan);
        return true;
      }
      if (type == "ODOM") {
        ParseOdom();
      } else if (type == "PARAM") {
        ParseParam();
      }
      // Other messages (RLASER, SYNC, TRUEPOS, RAWLASER*, NMEA*, ...) carry nothing a
      // front-laser scan stream needs.
    }
    return false;
  }

  [[noreturn]] void Fail(const std::string& what) const {
    if (source_.last_line_unterminated()) {
      throw CutOffLine{"the last line is cut off (no newline) and does not parse: " + what};
    }
    throw LogError(source_.path(), source_.line_number(), what);
  }

  double Number(size_t index, const char* field) const {
    if (index >= tokens_.size()) {
      Fail(std::string(tokens_[0]) + ": missing field " + field);
    }
    const std::string_view token = tokens_[index];
    double value = 0.0;
    const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
    if (result.ec != std::errc() || result.ptr != token.data() + token.size()) {
      Fail(std::string(tokens_[0]) + ": field " + std::to_string(index) + " (" + field +
           ") is not a number: '" + std::string(token) + "'");
    }
    return value;
  }

  double FiniteNumber(size_t index, const char* field) const {
    const double value = Number(index, field);
    if (!std::isfinite(value)) {
      Fail(std::string(tokens_[0]) + ": field " + std::to_string(index) + " (" + field +
           ") is not finite: '" + std::string(tokens_[index]) + "'");
    }
    return value;
  }

  long Count(size_t index, const char* field, long max) const {
    const double value = Number(index, field);
    if (!(value >= 0.0) || value != std::floor(value) || value > static_cast<double>(max)) {
      Fail(std::string(tokens_[0]) + ": field " + std::to_string(index) + " (" + field +
           ") is not a count in 0.." + std::to_string(max) + ": '" + std::string(tokens_[index]) +
           "'");
    }
    return static_cast<long>(value);
  }

  void ExpectFields(size_t expected, const char* layout) const {
    if (tokens_.size() != expected) {
      Fail(std::string(tokens_[0]) + ": expected " + std::to_string(expected) + " fields (" +
           layout + "), got " + std::to_string(tokens_.size()));
    }
  }

  Pose2D PoseAt(size_t index, const char* field) const {
    Pose2D p;
    p.x = FiniteNumber(index, field);
    p.y = FiniteNumber(index + 1, field);
    p.theta = NormalizeAngle(FiniteNumber(index + 2, field));
    return p;
  }

  void UpdateMaxRange() {
    if (options_.max_range_m > 0.0) {
      flaser_max_range_m_ = options_.max_range_m;
      info_.max_range_source = MaxRangeSource::kOption;
    } else if (param_max_range_m_ > 0.0) {
      flaser_max_range_m_ = param_max_range_m_;
      info_.max_range_source = MaxRangeSource::kLog;
    } else {
      flaser_max_range_m_ = kDefaultNoReturnRangeM;
      info_.max_range_source = MaxRangeSource::kDefault;
    }
    info_.max_range_m = flaser_max_range_m_;
  }

  // Fills scan->ranges_m from tokens_[first .. first+n) and the poses/timestamp.
  void FillCommon(size_t first_range, long n, size_t laser_pose, size_t robot_pose,
                  size_t timestamp, LaserScan* scan) {
    scan->ranges_m.resize(static_cast<size_t>(n));
    for (long i = 0; i < n; ++i) {
      // Ranges may be nan/inf (then no return); anything else non-numeric is an error.
      scan->ranges_m[i] = static_cast<float>(Number(first_range + i, "range"));
    }
    const Pose2D laser = PoseAt(laser_pose, "laser pose");
    scan->odom = PoseAt(robot_pose, "odometry pose");
    scan->ipc_timestamp = FiniteNumber(timestamp, "ipc_timestamp");
    const Pose2D derived = Between(scan->odom, laser);
    const Pose2D& stated = info_.front_laser_offset;
    if (std::abs(derived.x - stated.x) <= kOffsetSnapM &&
        std::abs(derived.y - stated.y) <= kOffsetSnapM &&
        std::abs(NormalizeAngle(derived.theta - stated.theta)) <= kOffsetSnapRad) {
      scan->laser_offset = stated;
    } else {
      scan->laser_offset = derived;
      ++info_.laser_pose_mismatches;
    }
    scan->odom = SignedOdometry(scan->odom, info_.odometry_readings == 0);
    if (options_.odometry_lead_s > 0.0) RetimeOdometry(scan);
    scan->source = source_.path() + ":" + std::to_string(source_.line_number());
    MarkNoReturns(scan);
  }

  // The log's odometry pose `raw` with each step's direction of travel taken from the
  // latest tv (see "Reversing" above). Links (ODOM lines; scan lines while the log has
  // had none) chain the steps; any other pose is its link's pose plus its offset from it.
  Pose2D SignedOdometry(const Pose2D& raw, bool link) {
    if (!has_odometry_) {
      has_odometry_ = true;
      link_raw_ = raw;
      link_signed_ = raw;
      return raw;
    }
    Pose2D step = Between(link_raw_, raw);
    if (!unsigned_pose_) {
      if (!(link && last_tv_ < -kReversingTvMps && step.x > kReversingStepM)) {
        if (link) link_raw_ = link_signed_ = raw;
        return raw;  // as written until the log shows that its pose ignores reversing
      }
      unsigned_pose_ = true;
      Warn(source_.path() + ":" + std::to_string(source_.line_number()) +
           ": the odometry pose moves forward (" + std::to_string(step.x) +
           " m) while the velocity is " + std::to_string(last_tv_) +
           " m/s: this log's pose ignores the direction of travel, so from here every odometry "
           "step taken while tv < 0 is read as a step backwards (LogInfo::odometry_reversals "
           "counts them)");
    }
    if (last_tv_ < 0.0) {
      step.x = -step.x;
      step.y = -step.y;
      if (link) ++info_.odometry_reversals;
    }
    const Pose2D corrected = Compose(link_signed_, step);
    if (link) {
      link_raw_ = raw;
      link_signed_ = corrected;
    }
    return corrected;
  }

  void Warn(const std::string& warning) const {
    if (options_.on_warning) {
      options_.on_warning(warning);
    } else {
      std::cerr << "warning: " << warning << "\n";
    }
  }

  // Replaces scan->odom by the odometry at ipc_timestamp - odometry_lead_s (see the
  // header comment); odom_history_ keeps the lines still needed for that.
  void RetimeOdometry(LaserScan* scan) {
    const double t = scan->ipc_timestamp;
    if (!odom_history_.empty() && t < odom_history_.back().first) {
      Fail("ipc_timestamp " + std::to_string(t) + " is earlier than the previous scan's (" +
           std::to_string(odom_history_.back().first) + "); odometry_lead_s needs them in order");
    }
    odom_history_.emplace_back(t, scan->odom);
    const double when = t - options_.odometry_lead_s;
    // Drop the lines no later query needs: keep the last one at or before `when`.
    while (odom_history_.size() > 1 && odom_history_[1].first <= when) odom_history_.pop_front();
    const auto& a = odom_history_.front();
    if (when <= a.first || odom_history_.size() == 1) {
      scan->odom = a.second;
      return;
    }
    const auto& b = odom_history_[1];
    const double f = (when - a.first) / (b.first - a.first);  // b.first > when > a.first
    scan->odom.x = a.second.x + f * (b.second.x - a.second.x);
    scan->odom.y = a.second.y + f * (b.second.y - a.second.y);
    scan->odom.theta =
        NormalizeAngle(a.second.theta + f * NormalizeAngle(b.second.theta - a.second.theta));
  }

  // FLASER n r1..rn x y theta odom_x odom_y odom_theta ipc_timestamp host logger_ts
  void ParseFlaser(LaserScan* scan) {
    const long n = Count(1, "num_readings", 100000);
    if (n < 2) Fail("FLASER: need at least 2 readings, got " + std::to_string(n));
    ExpectFields(static_cast<size_t>(n) + 11,
                 "FLASER n r1..rn x y theta odom_x odom_y odom_theta ipc_timestamp host "
                 "logger_timestamp");
    Number(static_cast<size_t>(n) + 10, "logger_timestamp");
    const size_t base = 2 + static_cast<size_t>(n);
    const double fov = info_.front_laser_fov_rad > 0.0 ? info_.front_laser_fov_rad : M_PI;
    scan->angle_min_rad = -fov / 2.0;
    scan->angle_increment_rad = (n % 2 == 0) ? fov / n : fov / (n - 1);
    scan->max_range_m = flaser_max_range_m_;
    FillCommon(2, n, base, base + 3, base + 6, scan);
  }

  // ROBOTLASER1 laser_type start_angle fov angular_resolution maximum_range accuracy
  //   remission_mode n r1..rn num_remissions m1..mk laser_x laser_y laser_theta
  //   robot_x robot_y robot_theta tv rv forward_safety_dist side_safety_dist
  //   [turn_axis] ipc_timestamp host logger_timestamp
  // (turn_axis is written by CARMEN >= 0.6; older logs lack it).
  void ParseRobotLaser(LaserScan* scan) {
    const double start_angle = FiniteNumber(2, "start_angle");
    const double fov = FiniteNumber(3, "field_of_view");
    const double resolution = FiniteNumber(4, "angular_resolution");
    const double max_range = FiniteNumber(5, "maximum_range");
    const long n = Count(8, "num_readings", 100000);
    if (n < 1) Fail("ROBOTLASER1: no readings");
    const size_t remissions = 9 + static_cast<size_t>(n);
    const long k = Count(remissions, "num_remissions", 100000);
    const size_t tail = remissions + 1 + static_cast<size_t>(k);
    const size_t rest = tokens_.size() > tail ? tokens_.size() - tail : 0;
    if (rest != 13 && rest != 14) {
      Fail("ROBOTLASER1: expected " + std::to_string(tail + 14) + " fields (" + std::to_string(n) +
           " readings, " + std::to_string(k) + " remissions), got " +
           std::to_string(tokens_.size()));
    }
    if (!(resolution > 0.0) && n > 1) Fail("ROBOTLASER1: angular_resolution must be > 0");
    (void)fov;
    last_tv_ = Number(tail + 6, "velocity/safety field");
    for (size_t i = tail + 7; i < tokens_.size() - 2; ++i) Number(i, "velocity/safety field");
    Number(tokens_.size() - 1, "logger_timestamp");
    scan->angle_min_rad = start_angle;
    scan->angle_increment_rad = resolution;
    if (options_.max_range_m > 0.0) {
      scan->max_range_m = options_.max_range_m;
      info_.max_range_source = MaxRangeSource::kOption;
    } else if (max_range > 0.0) {
      scan->max_range_m = max_range;
      info_.max_range_source = MaxRangeSource::kLog;
      if (info_.front_laser_max_m <= 0.0) info_.front_laser_max_m = max_range;
    } else {
      scan->max_range_m = flaser_max_range_m_;
    }
    info_.max_range_m = scan->max_range_m;
    FillCommon(9, n, tail, tail + 3, tokens_.size() - 3, scan);
  }

  // ODOM x y theta tv rv accel ipc_timestamp host logger_timestamp
  void ParseOdom() {
    ExpectFields(10, "ODOM x y theta tv rv accel ipc_timestamp host logger_timestamp");
    OdometryReading odometry;
    last_tv_ = Number(4, "tv/rv/accel");
    for (size_t i = 5; i < 7; ++i) Number(i, "tv/rv/accel");
    odometry.pose = SignedOdometry(PoseAt(1, "pose"), true);
    odometry.ipc_timestamp = FiniteNumber(7, "ipc_timestamp");
    Number(9, "logger_timestamp");
    ++info_.odometry_readings;
    if (options_.on_odometry) options_.on_odometry(odometry);
  }

  // PARAM name value [ipc_timestamp] host logger_timestamp. Only the laser geometry
  // matters here; other parameters are skipped unparsed.
  void ParamValue(double* value) const {
    if (tokens_.size() < 3) Fail("PARAM: missing value");
    *value = FiniteNumber(2, "value");
  }

  void ParseParam() {
    if (tokens_.size() < 3) Fail("PARAM: expected 'PARAM name value ...'");
    const std::string_view name = tokens_[1];
    // CARMEN's robot module: laser = base (+) (offset, side_offset, angular_offset).
    if (name == "robot_frontlaser_offset") {
      ParamValue(&info_.front_laser_offset.x);
      info_.has_front_laser_offset = true;
    } else if (name == "robot_frontlaser_side_offset") {
      ParamValue(&info_.front_laser_offset.y);
      info_.has_front_laser_offset = true;
    } else if (name == "robot_frontlaser_angular_offset") {
      double theta = 0.0;
      ParamValue(&theta);
      info_.front_laser_offset.theta = NormalizeAngle(theta);
      info_.has_front_laser_offset = true;
    } else if (name == "laser_front_laser_fov") {
      double fov_deg = 0.0;
      ParamValue(&fov_deg);
      if (!(fov_deg > 0.0 && fov_deg <= 360.0))
        Fail("PARAM laser_front_laser_fov must be in (0, 360] degrees, got " +
             std::string(tokens_[2]));
      info_.front_laser_fov_rad = M_PI * (fov_deg / 180.0);
    } else if (name == "robot_front_laser_max") {
      double max_range = 0.0;
      ParamValue(&max_range);
      if (!(max_range > 0.0)) Fail("PARAM robot_front_laser_max must be > 0");
      param_max_range_m_ = max_range;
      info_.front_laser_max_m = max_range;
      UpdateMaxRange();
    }
  }

  ReaderOptions options_;
  LineSource source_;
  LogInfo info_;
  std::vector<std::string_view> tokens_;
  bool seen_message_ = false;
  bool ended_ = false;
  std::deque<std::pair<double, Pose2D>> odom_history_;  // (ipc_timestamp, odom), odometry_lead_s
  // SignedOdometry: the last link's pose as written and as corrected; the latest tv.
  bool has_odometry_ = false;
  bool unsigned_pose_ = false;
  Pose2D link_raw_;
  Pose2D link_signed_;
  double last_tv_ = 0.0;
  double param_max_range_m_ = 0.0;
  double flaser_max_range_m_ = kDefaultNoReturnRangeM;
};

}  // namespace

std::unique_ptr<LogReaderInterface> OpenCarmenLog(const std::string& path,
                                                  const ReaderOptions& options) {
  return std::make_unique<CarmenReader>(path, options);
}

}  // namespace fogslam_io
