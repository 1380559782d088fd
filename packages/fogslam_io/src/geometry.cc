#include "fogslam_io/geometry.h"

#include <cmath>

namespace fogslam_io {

double NormalizeAngle(double a) {
  a = std::fmod(a, 2.0 * M_PI);
  if (a <= -M_PI) a += 2.0 * M_PI;
  if (a > M_PI) a -= 2.0 * M_PI;
  return a;
}

Pose2D Compose(const Pose2D& a, const Pose2D& b) {
  const double c = std::cos(a.theta), s = std::sin(a.theta);
  return {a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, NormalizeAngle(a.theta + b.theta)};
}

Pose2D Inverse(const Pose2D& a) {
  const double c = std::cos(a.theta), s = std::sin(a.theta);
  return {-c * a.x - s * a.y, s * a.x - c * a.y, NormalizeAngle(-a.theta)};
}

Pose2D Between(const Pose2D& a, const Pose2D& b) { return Compose(Inverse(a), b); }

}  // namespace fogslam_io
