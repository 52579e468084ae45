// The covariance of a fit's global parameters when every residual block depends on them and on
// one small block of its own (the joint world fit: Eq. (1)'s dozen parameters and one rigid
// placement per frame), through the Schur complement of the normal equations.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <ceres/ceres.h>

namespace koi::fit::detail {

// (JᵀJ)⁻¹'s block of `global` into cov, in its ambient coordinates (zero rows and columns for the
// entries a SubsetManifold holds fixed), from J at the current values, with every local block
// eliminated. False, as ceres::Covariance's DENSE_SVD with null_space_rank 0 says, when JᵀJ is
// rank deficient: a local block's columns, or the rows left once they are eliminated, have
// (σ_min / σ_max)² below min_reciprocal_condition. Throws std::logic_error when a residual block
// depends on two local blocks.
bool schur_covariance(ceres::Problem& pb, double* global, const std::vector<double*>& local,
                      double min_reciprocal_condition, Eigen::MatrixXd& cov);

}  // namespace koi::fit::detail
