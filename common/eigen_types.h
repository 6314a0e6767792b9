// Eigen aliases used across the learning core.
//
// Convention: batches are column-major with one column per sample, e.g. observations are
// (obs_dim x batch). Layer weights are (out x in), so a forward pass is one GEMM `W * X`.
#pragma once

#include <Eigen/Core>

namespace rqf {

template <typename Scalar>
using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;  // column-major

template <typename Scalar>
using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

template <typename Scalar>
using MatrixRef = Eigen::Ref<const Matrix<Scalar>>;

using MatrixXf = Matrix<float>;
using VectorXf = Vector<float>;

}  // namespace rqf
