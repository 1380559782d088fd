// MRPT rawlog reader, one serialized object at a time through CFileGZInputStream (which
// reads plain and gzip-compressed rawlogs alike). Both rawlog layouts are accepted:
// * observation-only: a flat sequence of CObservation objects; the robot's odometry is
//   the latest CObservationOdometry before each CObservation2DRangeScan;
// * action-observation: alternating CActionCollection / CSensoryFrame; the odometry is
//   the composition of every CActionRobotMovement2D's mean pose change from (0,0,0).
// A scan's beams follow MRPT's convention: `aperture` spread over N beams with both ends
// included, centred on the sensor's x axis; clockwise scans (rightToLeft == false) are
// reversed so that angles always increase with the index. Frames: sensorPose (x, y,
// yaw) is the laser in the base frame. A beam is valid when MRPT says so and it is a
// hit by MarkNoReturns with max_range_m = ReaderOptions::max_range_m, else maxRange.
//
// MRPT's deserializer resizes a string or a vector to the length it reads before it
// reads the data, so a corrupt length would have it allocate (and zero) gigabytes from a
// few bytes of file. Before MRPT reads an object, RawlogCheck walks its serialized bytes
// for the classes this reader uses, at the serialization versions MRPT 2.5 writes
// (CObservation2DRangeScan 6-7, CObservationOdometry 2, CSensoryFrame 2,
// CActionCollection 0, CActionRobotMovement2D 7, CPosePDFGaussian 2, CPose2D 1,
// CPose3D 3), reading the file ahead only as far as each length says, so that a length
// beyond the end of the file is an error naming the object, the class and the field,
// and MRPT then reads from bytes that are all there. An object of another class or
// version (a camera, an IMU, an older rawlog's scan) is not walked: MRPT reads it from
// the file as it is, with only its containers' counts checked against the file.
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/io/CStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/rtti/CObject.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/datetime.h>

#include <algorithm>
#include <cstring>
#include <deque>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "fogslam_io/geometry.h"
#include "fogslam_io/log_reader.h"
#include "readers.h"

namespace fogslam_io {
namespace {

using mrpt::obs::CObservation2DRangeScan;

// A corrupt object found by RawlogCheck; the reader adds the file and the object number.
struct CorruptObject {
  std::string what;
};

// The file as MRPT reads it, with a look-ahead buffer in front: RawlogCheck fills the
// buffer with an object's bytes, MRPT then reads the buffer first and the file after it.
class LookaheadStream final : public mrpt::io::CStream {
 public:
  explicit LookaheadStream(mrpt::io::CStream* file) : file_(file) {}

  size_t Read(void* buffer, size_t count) override {
    auto* out = static_cast<char*>(buffer);
    const size_t from_buffer = std::min(count, buffer_.size() - pos_);
    std::memcpy(out, buffer_.data() + pos_, from_buffer);
    pos_ += from_buffer;
    if (pos_ == buffer_.size()) {
      buffer_.clear();
      pos_ = 0;
    }
    size_t done = from_buffer;
    while (done < count) {
      const size_t got = file_->Read(out + done, count - done);
      if (got == 0) break;
      done += got;
    }
    delivered_ += done;
    return done;
  }
  size_t Write(const void*, size_t) override { return 0; }
  uint64_t Seek(int64_t, TSeekOrigin) override {
    throw std::logic_error("LookaheadStream: no seeking");
  }
  uint64_t getTotalBytesCount() const override { return file_->getTotalBytesCount(); }
  uint64_t getPosition() const override { return delivered_; }

  // Buffers the file until `end` bytes lie ahead of the read position, or the file ends;
  // returns how many lie ahead. Reads at most what `end` asks for (and 64 kB beyond), so a
  // corrupt length costs no more memory than the file holds.
  size_t Fill(size_t end) {
    while (buffer_.size() - pos_ < end) {
      const size_t want =
          std::min<size_t>(std::max<size_t>(end - (buffer_.size() - pos_), kChunk), kMaxChunk);
      const size_t old = buffer_.size();
      buffer_.resize(old + want);
      const size_t got = file_->Read(&buffer_[old], want);
      buffer_.resize(old + got);
      if (got == 0) break;
    }
    return buffer_.size() - pos_;
  }
  // The byte `at` ahead of the read position; Fill must have buffered it.
  uint8_t At(size_t at) const { return static_cast<uint8_t>(buffer_[pos_ + at]); }
  uint64_t delivered() const { return delivered_; }

 private:
  static constexpr size_t kChunk = 64 * 1024;
  static constexpr size_t kMaxChunk = 16 * 1024 * 1024;
  mrpt::io::CStream* file_;
  std::string buffer_;
  size_t pos_ = 0;
  uint64_t delivered_ = 0;
};

// Walks one serialized object (MRPT's framing: 0x80 | name length, the class name, a
// version byte, the fields, the end mark 0x88) ahead of MRPT, checking each length and
// count against the bytes the file has left. Layouts are those of MRPT 2.5's
// serializeFrom for the versions listed at the top of this file.
class RawlogCheck {
 public:
  explicit RawlogCheck(LookaheadStream* in) : in_(in) {}

  enum class Result { kEnd, kChecked, kNotWalked };

  // Walks the next top-level object. kEnd: the file has no byte left; kChecked: every byte
  // of the object is buffered and `size()` long; kNotWalked: it holds a class or version
  // this check does not know, and MRPT reads it from the file. Throws CorruptObject.
  Result Next() {
    at_ = 0;
    classes_.clear();
    top_class_.clear();
    if (in_->Fill(1) == 0) return Result::kEnd;
    return Object() ? Result::kChecked : Result::kNotWalked;
  }
  size_t size() const { return at_; }
  // The outermost class walked, for messages ("" before its name is read).
  std::string top_class() const { return top_class_; }

 private:
  static constexpr uint32_t kMaxThrunSamples = 1000000;
  // The fewest bytes a serialized object takes (a one-letter name, version, end mark).
  static constexpr size_t kMinObjectBytes = 4;

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    std::string where;
    for (const std::string& c : classes_) where += (where.empty() ? "" : " > ") + c;
    throw CorruptObject{(where.empty() ? std::string("object header") : where) + ": " + field +
                        ": " + what};
  }
  // Makes sure `n` more bytes are in the file.
  void Need(uint64_t n, const std::string& field, const std::string& what) {
    const size_t left = in_->Fill(at_ + n) - at_;
    if (left < n) {
      Fail(field, what + " (" + std::to_string(n) + " bytes), but the file ends " +
                      std::to_string(left) + " bytes later");
    }
  }
  void Skip(uint64_t n, const std::string& field) {
    Need(n, field, "needs");
    at_ += n;
  }
  uint8_t U8(const std::string& field) {
    Need(1, field, "needs");
    return in_->At(at_++);
  }
  uint32_t U32(const std::string& field) {
    Need(4, field, "needs");
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(in_->At(at_ + i)) << (8 * i);
    at_ += 4;
    return v;
  }
  bool Bool(const std::string& field) {
    const uint8_t b = U8(field);
    if (b > 1) Fail(field, std::to_string(b) + " (a bool: 0 or 1)");
    return b == 1;
  }
  void String(const std::string& field) {
    const uint32_t n = U32(field + " length");
    Need(n, field, "a string of " + std::to_string(n) + " characters");
    at_ += n;
  }
  // `count` elements of `size` bytes each.
  void Array(uint64_t count, uint64_t size, const std::string& field) {
    Need(count * size, field,
         std::to_string(count) + " elements of " + std::to_string(size) + " bytes");
    at_ += count * size;
  }
  // A container's count, checked against the file before MRPT makes room for it.
  uint32_t Count(const std::string& field) {
    const uint32_t n = U32(field);
    const size_t left = in_->Fill(at_ + uint64_t{n} * kMinObjectBytes) - at_;
    if (left / kMinObjectBytes < n) {
      Fail(field, std::to_string(n) + " objects, but the file ends " + std::to_string(left) +
                      " bytes later (an object takes at least " + std::to_string(kMinObjectBytes) +
                      ")");
    }
    return n;
  }

  // The class MRPT makes of a serialized name, without its namespace: MRPT 2 writes
  // namespaced names, older rawlogs bare ones, and MRPT's lookup takes a name by its last
  // part too, so the check dispatches on the class MRPT will read, not the name's text.
  static std::string Bare(const mrpt::rtti::TRuntimeClassId& id) {
    const std::string name = id.className;
    const size_t colon = name.rfind("::");
    return colon == std::string::npos ? name : name.substr(colon + 2);
  }

  // One object, nested or not; false when it is not walked (see Next). `expected`: the
  // class a field of a known class holds (MRPT refuses any other there), or "" for any.
  bool Object(const char* expected = "") {
    const uint8_t head = U8("class name length");
    // MRPT's format before 0.5.5: three zero bytes after the length, a 4-byte version and
    // no end mark.
    const bool old_format = (head & 0x80) == 0;
    if (old_format) {
      for (int i = 0; i < 3; ++i) {
        if (U8("class name length") != 0) {
          Fail("class name length", "not 0 in the old object format's 4 bytes");
        }
      }
    }
    const size_t len = head & 0x7f;
    Need(len, "class name", "needs");
    std::string name(len, '\0');
    for (size_t i = 0; i < len; ++i) name[i] = static_cast<char>(in_->At(at_ + i));
    at_ += len;
    if (classes_.empty()) top_class_ = name;
    if (name == "nullptr") {
      classes_.push_back(name);
      if (old_format) U32("version");
    } else {
      const mrpt::rtti::TRuntimeClassId* id = mrpt::rtti::findRegisteredClass(name);
      if (id == nullptr) Fail("class name", "'" + name + "' is no class MRPT knows");
      const std::string bare = Bare(*id);
      if (*expected != '\0' && bare != expected) {
        Fail("class name", "'" + name + "' where MRPT reads a " + expected);
      }
      classes_.push_back(name);
      uint32_t version = old_format ? U32("version") : U8("version");
      classes_.back() += " (version " + std::to_string(version) + ")";
      if (version > 254) Fail("version", "beyond 254");
      if (!Fields(bare, static_cast<uint8_t>(version))) return false;
    }
    if (old_format) {
      classes_.pop_back();
      return true;
    }
    const uint8_t end = U8("end mark");
    if (end != 0x88) {
      Fail("end mark", "byte " + std::to_string(end) + " where MRPT ends an object with 136");
    }
    classes_.pop_back();
    return true;
  }

  bool Fields(const std::string& name, uint8_t version) {
    if (name == "CPose2D" && version == 1) {
      Skip(3 * 8, "x, y, phi");
    } else if (name == "CPose3D" && version == 3) {
      Skip(12 * 8, "translation and rotation matrix");
    } else if (name == "CPosePDFGaussian" && version == 2) {
      if (!Object("CPose2D")) return false;  // mean
      Skip(6 * 8, "cov");
    } else if (name == "CObservationOdometry" && version == 2) {
      if (!Object("CPose2D")) return false;  // odometry
      String("sensorLabel");
      Skip(8, "timestamp");
      if (Bool("hasEncodersInfo")) Skip(2 * 4, "encoderLeftTicks, encoderRightTicks");
      if (Bool("hasVelocities")) Skip(3 * 8, "velocityLocal");
    } else if (name == "CObservation2DRangeScan" && (version == 6 || version == 7)) {
      Skip(4, "aperture");
      Bool("rightToLeft");
      Skip(4, "maxRange");
      if (!Object("CPose3D")) return false;  // sensorPose
      const uint32_t n = U32("scan size");
      Array(n, 4, "scan");
      Array(n, 1, "validRange");
      Skip(4 + 8 + 4, "stdError, timestamp, beamAperture");
      String("sensorLabel");
      Skip(8, "deltaPitch");
      if (version >= 7 && Bool("hasIntensity")) Array(n, 4, "intensity");
    } else if (name == "CSensoryFrame" && version == 2) {
      const uint32_t n = Count("observation count");
      for (uint32_t i = 0; i < n; ++i) {
        if (!Object()) return false;
      }
    } else if (name == "CActionCollection" && version == 0) {
      const uint32_t n = Count("action count");
      for (uint32_t i = 0; i < n; ++i) {
        if (!Object()) return false;
      }
    } else if (name == "CActionRobotMovement2D" && version == 7) {
      const uint32_t method = U32("estimationMethod");
      // emOdometry (0): the raw increment and the motion model; else the pose change's PDF.
      if (method == 0) {
        if (!Object("CPose2D")) return false;  // rawOdometryIncrementReading
        const uint32_t model = U32("motionModelConfiguration.modelSelection");
        Skip(6 * 4, "gaussianModel");
        const uint32_t samples = U32("thrunModel.nParticlesCount");
        // MRPT draws this many samples as it reads the object (Thrun's model).
        if (model != 0 && samples > kMaxThrunSamples) {
          Fail("thrunModel.nParticlesCount", std::to_string(samples) + " samples (at most " +
                                                 std::to_string(kMaxThrunSamples) + ")");
        }
        Skip(6 * 4, "thrunModel");
      } else {
        if (!Object()) return false;  // poseChange
      }
      if (Bool("hasVelocities")) Skip(3 * 8, "velocityLocal");
      if (Bool("hasEncodersInfo")) Skip(2 * 4, "encoderLeftTicks, encoderRightTicks");
      Skip(8, "timestamp");
    } else {
      return false;
    }
    return true;
  }

  LookaheadStream* in_;
  size_t at_ = 0;
  std::vector<std::string> classes_;
  std::string top_class_;
};

class RawlogReader final : public LogReaderInterface {
 public:
  RawlogReader(const std::string& path, const ReaderOptions& options)
      : path_(path), options_(options) {
    info_.format = "rawlog";
    std::string error;
    if (!stream_.open(path, error)) throw LogError(path, 0, "cannot open rawlog: " + error);
    if (options_.max_range_m > 0.0) {
      info_.max_range_m = options_.max_range_m;
      info_.max_range_source = MaxRangeSource::kOption;
    }
  }

  bool Next(LaserScan* scan) override {
    while (pending_.empty()) {
      if (!ReadOne()) return false;
    }
    *scan = std::move(pending_.front());
    pending_.pop_front();
    return true;
  }

  const LogInfo& info() const override { return info_; }

 private:
  // Reads one top-level object; false at the end of the file.
  bool ReadOne() {
    if (done_) return false;
    const std::string object_name = "object #" + std::to_string(index_);
    RawlogCheck::Result checked;
    try {
      checked = check_.Next();
    } catch (const CorruptObject& e) {
      throw LogError(path_, 0, object_name + ": " + e.what);
    }
    if (checked == RawlogCheck::Result::kEnd) {
      done_ = true;
      return false;
    }
    const std::string named = object_name + " (" + check_.top_class() + ")";
    const uint64_t before = lookahead_.delivered();
    mrpt::serialization::CSerializable::Ptr object;
    try {
      auto archive = mrpt::serialization::archiveFrom(lookahead_);
      object = archive.ReadObject();
    } catch (const std::bad_alloc&) {
      throw LogError(path_, 0,
                     named +
                         ": cannot deserialize: MRPT could not allocate what a length in "
                         "it says (a corrupt length)");
    } catch (const std::exception& e) {
      // MRPT's messages carry a long stack trace; its first line says what happened.
      std::string what = e.what();
      const size_t nl = what.find('\n');
      if (nl != std::string::npos) what.resize(nl);
      throw LogError(path_, 0, named + ": cannot deserialize: " + what);
    }
    const uint64_t read = lookahead_.delivered() - before;
    if (checked == RawlogCheck::Result::kChecked && read != check_.size()) {
      throw LogError(path_, 0,
                     named + ": MRPT read " + std::to_string(read) + " bytes of it, the check " +
                         std::to_string(check_.size()));
    }
    ++index_;
    if (!object) return true;  // a serialized null pointer: nothing to do
    if (auto sf = std::dynamic_pointer_cast<mrpt::obs::CSensoryFrame>(object)) {
      for (const auto& obs : *sf) HandleObservation(obs);
    } else if (auto actions = std::dynamic_pointer_cast<mrpt::obs::CActionCollection>(object)) {
      if (auto move = actions->getBestMovementEstimation()) {
        const mrpt::poses::CPose2D change = move->poseChange->getMeanVal();
        action_odom_ = Compose(action_odom_, Pose2D{change.x(), change.y(), change.phi()});
        OdometryReading reading;
        reading.ipc_timestamp = mrpt::Clock::toDouble(move->timestamp);
        reading.pose = action_odom_;
        EmitOdometry(reading);
        odom_ = action_odom_;
      }
    } else if (auto obs = std::dynamic_pointer_cast<mrpt::obs::CObservation>(object)) {
      HandleObservation(obs);
    }
    return true;
  }

  void EmitOdometry(const OdometryReading& reading) {
    ++info_.odometry_readings;
    if (options_.on_odometry) options_.on_odometry(reading);
  }

  void HandleObservation(const mrpt::obs::CObservation::Ptr& obs) {
    if (auto odometry = std::dynamic_pointer_cast<mrpt::obs::CObservationOdometry>(obs)) {
      odom_ = Pose2D{odometry->odometry.x(), odometry->odometry.y(),
                     NormalizeAngle(odometry->odometry.phi())};
      OdometryReading reading;
      reading.ipc_timestamp = mrpt::Clock::toDouble(odometry->timestamp);
      reading.pose = odom_;
      EmitOdometry(reading);
      return;
    }
    auto laser = std::dynamic_pointer_cast<CObservation2DRangeScan>(obs);
    if (!laser) return;
    const size_t n = laser->getScanSize();
    if (n < 2) {
      throw LogError(path_, 0,
                     "object #" + std::to_string(index_ - 1) + ": CObservation2DRangeScan with " +
                         std::to_string(n) + " beams");
    }
    // MRPT reads the flag's byte from the file into the bool as it is: anything but 0 or 1
    // is a corrupt file (and reading such a bool is undefined behaviour), so its byte is
    // looked at, not the bool.
    unsigned char right_to_left_byte = 0;
    static_assert(sizeof(laser->rightToLeft) == 1, "bool is one byte");
    std::memcpy(&right_to_left_byte, &laser->rightToLeft, 1);
    if (right_to_left_byte > 1) {
      throw LogError(path_, 0,
                     "object #" + std::to_string(index_ - 1) +
                         ": CObservation2DRangeScan with rightToLeft = " +
                         std::to_string(right_to_left_byte) + " (a bool: 0 or 1)");
    }
    const bool right_to_left = right_to_left_byte == 1;
    LaserScan scan;
    scan.ipc_timestamp = mrpt::Clock::toDouble(laser->timestamp);
    scan.odom = odom_;
    scan.laser_offset = Pose2D{laser->sensorPose.x(), laser->sensorPose.y(),
                               NormalizeAngle(laser->sensorPose.yaw())};
    scan.angle_increment_rad = laser->aperture / static_cast<double>(n - 1);
    scan.angle_min_rad = -0.5 * laser->aperture;
    if (options_.max_range_m > 0.0) {
      scan.max_range_m = options_.max_range_m;
    } else {
      scan.max_range_m = laser->maxRange;
      info_.max_range_m = laser->maxRange;
      info_.max_range_source = MaxRangeSource::kLog;
    }
    scan.ranges_m.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const size_t k = right_to_left ? i : n - 1 - i;
      scan.ranges_m[i] = laser->getScanRange(k);
    }
    MarkNoReturns(&scan);
    for (size_t i = 0; i < n; ++i) {
      const size_t k = right_to_left ? i : n - 1 - i;
      if (!laser->getScanRangeValidity(k)) scan.valid[i] = 0;
    }
    scan.source = path_ + "#" + std::to_string(index_ - 1);
    if (!info_.has_front_laser_offset) {
      info_.front_laser_offset = scan.laser_offset;
      info_.has_front_laser_offset = true;
      info_.front_laser_max_m = laser->maxRange;
    }
    pending_.push_back(std::move(scan));
  }

  std::string path_;
  ReaderOptions options_;
  mrpt::io::CFileGZInputStream stream_;
  LookaheadStream lookahead_{&stream_};
  RawlogCheck check_{&lookahead_};
  LogInfo info_;
  std::deque<LaserScan> pending_;
  Pose2D odom_;
  Pose2D action_odom_;
  bool done_ = false;
  long index_ = 0;
};

}  // namespace

std::unique_ptr<LogReaderInterface> OpenRawlog(const std::string& path,
                                               const ReaderOptions& options) {
  return std::make_unique<RawlogReader>(path, options);
}

}  // namespace fogslam_io
