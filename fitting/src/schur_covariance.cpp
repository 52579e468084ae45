// Why not ceres::Covariance: its DENSE_SVD factors the whole Jacobian, whose columns are the dozen
// global parameters and three per frame, at O(rows · columns²): 6 minutes for the SLEAP fly file's
// few thousand frames (tests/fitting/test_trackers.cpp), hours for a long recording. Its SPARSE_QR
// is fast, but the last digits of its covariance changed between a batch and its rerun (the batch
// crash test). Eliminating the frames' blocks one 3 x 3 system at a time costs O(rows · 15²) and
// sums in a fixed order, so the result is the same on every run. The elimination works on the
// Jacobian's rows, not on the normal equations: each frame's rows are rotated by the QR
// factorization of its placement columns, and the rows left free of the placement (the Schur
// complement's square root) are stacked and factored by SVD, so no condition number is squared.
#include "schur_covariance.hpp"

#include <algorithm>
#include <stdexcept>

#include <Eigen/QR>
#include <Eigen/SVD>

namespace koi::fit::detail {
namespace {

// True when the columns of m are independent at the tolerance: (σ_min / σ_max)² above rel, as
// ceres::Covariance tests the normal matrix's eigenvalues.
bool full_rank(const Eigen::JacobiSVD<Eigen::MatrixXd>& svd, double rel) {
  const Eigen::VectorXd& sv = svd.singularValues();  // descending
  if (sv.size() == 0) return true;
  const double ratio = sv[sv.size() - 1] / sv[0];
  return sv[0] > 0 && ratio * ratio > rel;
}

}  // namespace

bool schur_covariance(ceres::Problem& pb, double* global, const std::vector<double*>& local,
                      double min_reciprocal_condition, Eigen::MatrixXd& cov) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks.push_back(global);
  eo.parameter_blocks.insert(eo.parameter_blocks.end(), local.begin(), local.end());
  eo.num_threads = 1;
  ceres::CRSMatrix J;
  if (!pb.Evaluate(eo, nullptr, nullptr, nullptr, &J)) throw std::runtime_error("the Jacobian could not be evaluated");

  // Columns: the global block's tangent space first, then each local block's.
  const int ng = pb.ParameterBlockTangentSize(global);
  std::vector<int> start(local.size() + 1, ng);
  for (std::size_t k = 0; k < local.size(); ++k) start[k + 1] = start[k] + pb.ParameterBlockTangentSize(local[k]);
  auto block_of = [&](int col) {  // the local block holding column col (col >= ng)
    return static_cast<std::size_t>(std::upper_bound(start.begin(), start.end(), col) - start.begin() - 1);
  };
  // Each row's local block (local.size(): none).
  std::vector<std::size_t> row_block(J.num_rows, local.size());
  std::vector<std::vector<int>> rows_of(local.size());
  for (int r = 0; r < J.num_rows; ++r) {
    for (int e = J.rows[r]; e < J.rows[r + 1]; ++e) {
      if (J.cols[e] < ng) continue;
      const std::size_t kb = block_of(J.cols[e]);
      if (row_block[r] != local.size() && row_block[r] != kb)
        throw std::logic_error("schur_covariance: a residual depends on two local parameter blocks");
      row_block[r] = kb;
    }
    if (row_block[r] < local.size()) rows_of[row_block[r]].push_back(r);
  }

  // The reduced rows: the rows without a local block as they are, and per local block its rows
  // rotated by Qᵀ of its columns' QR, less the first n_k, which hold the placement.
  std::vector<Eigen::RowVectorXd> reduced;
  for (int r = 0; r < J.num_rows; ++r) {
    if (row_block[r] != local.size()) continue;
    Eigen::RowVectorXd g = Eigen::RowVectorXd::Zero(ng);
    for (int e = J.rows[r]; e < J.rows[r + 1]; ++e) g[J.cols[e]] = J.values[e];
    reduced.push_back(g);
  }
  for (std::size_t k = 0; k < local.size(); ++k) {
    const int nk = start[k + 1] - start[k], m = static_cast<int>(rows_of[k].size());
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(m, ng), F = Eigen::MatrixXd::Zero(m, nk);
    for (int i = 0; i < m; ++i)
      for (int e = J.rows[rows_of[k][i]]; e < J.rows[rows_of[k][i] + 1]; ++e)
        (J.cols[e] < ng ? G(i, J.cols[e]) : F(i, J.cols[e] - start[k])) = J.values[e];
    if (m < nk || !full_rank(Eigen::JacobiSVD<Eigen::MatrixXd>(F), min_reciprocal_condition)) return false;
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(F);
    const Eigen::MatrixXd QtG = qr.householderQ().transpose() * G;
    for (int i = nk; i < m; ++i) reduced.push_back(QtG.row(i));
  }
  Eigen::MatrixXd Js(reduced.size(), ng);
  for (std::size_t i = 0; i < reduced.size(); ++i) Js.row(static_cast<Eigen::Index>(i)) = reduced[i];
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Js, Eigen::ComputeThinV);
  if (static_cast<int>(reduced.size()) < ng || !full_rank(svd, min_reciprocal_condition)) return false;
  const Eigen::MatrixXd Vs = svd.matrixV() * svd.singularValues().cwiseInverse().asDiagonal();
  const Eigen::MatrixXd cov_tangent = Vs * Vs.transpose();

  // Back to the ambient coordinates through the manifold's plus-Jacobian, as ceres::Covariance
  // reports its blocks.
  const int na = pb.ParameterBlockSize(global);
  const ceres::Manifold* manifold = pb.GetManifold(global);
  if (!manifold) {
    cov = cov_tangent;
    return true;
  }
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> P(na, ng);
  manifold->PlusJacobian(global, P.data());
  cov = P * cov_tangent * P.transpose();
  return true;
}

}  // namespace koi::fit::detail
