// Fixed-size Eigen types of the model. Homogeneous quantities are Vec3: points (x, 1),
// scene lines (a, b, c) meaning a xi + b eta + c = 0, and circle centers (n, s) ~ (m, 1).
#pragma once

#include <Eigen/Core>

namespace divcam::model {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Mat34 = Eigen::Matrix<double, 3, 4>;

}  // namespace divcam::model
