#ifndef FOGSLAM_IO_GEOMETRY_H_
#define FOGSLAM_IO_GEOMETRY_H_

#include "fogslam_io/types.h"

namespace fogslam_io {

// Wraps an angle to (-pi, pi].
double NormalizeAngle(double a);

// a ⊕ b: the pose b, given in a's frame, expressed in a's parent frame.
Pose2D Compose(const Pose2D& a, const Pose2D& b);

// a⁻¹.
Pose2D Inverse(const Pose2D& a);

// a⁻¹ ⊕ b: the pose b expressed in the frame of a.
Pose2D Between(const Pose2D& a, const Pose2D& b);

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_GEOMETRY_H_
