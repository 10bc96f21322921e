#include "actiond/recognition/kernel_ridge.hpp"

#include "actiond/core/error.hpp"
#include "column_product.hpp"
#include "json_matrix.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace actiond::recognition {

namespace {

// Squared distances between the rows of Z (n x d), from the Gram matrix: |a - b|^2 = |a|^2 + |b|^2 - 2 a'b.
Eigen::MatrixXd squared_distances(const Eigen::MatrixXd& Z) {
  const Eigen::VectorXd sq = Z.rowwise().squaredNorm();
  Eigen::MatrixXd D = -2 * (Z * Z.transpose());
  D.colwise() += sq;
  D.rowwise() += sq.transpose();
  return D.cwiseMax(0.0);
}

// gamma_scale / the mean squared distance between distinct samples.
float relative_gamma(const Eigen::MatrixXd& D, double gamma_scale) {
  const Eigen::Index n = D.rows();
  const double mean_d = n > 1 ? D.sum() / double(n * (n - 1)) : 1.0;
  return float(gamma_scale / std::max(mean_d, 1e-12));
}

}  // namespace

void KernelRidgeClassifier::set_blocks(const std::vector<int>& widths) { widths_ = widths; }

std::vector<int> KernelRidgeClassifier::blocks() const {
  std::vector<int> w;
  for (const Block& b : blocks_) w.push_back(b.width);
  return w;
}

void KernelRidgeClassifier::fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) {
  const Eigen::Index n = X.rows();
  if (n == 0 || classes <= 0 || size_t(n) != y.size()) throw InputError("kelm: no training samples");
  input_dims_ = int(X.cols());
  blocks_.clear();
  Eigen::MatrixXd K;
  if (block_components_ > 0) {
    fit_blocks(X, K);
  } else {
    samples_ = X;
    sq_norms_ = X.rowwise().squaredNorm();
    const Eigen::MatrixXd D = squared_distances(X.cast<double>());
    gamma_ = relative_gamma(D, gamma_scale_);
    K = (-double(gamma_) * D).array().exp().matrix();
  }
  K.diagonal().array() += 1.0 / c_;
  Eigen::MatrixXd T = Eigen::MatrixXd::Constant(n, classes, -1.0);
  for (Eigen::Index i = 0; i < n; ++i) T(i, y[size_t(i)]) = 1.0;
  Eigen::LLT<Eigen::MatrixXd> llt(K);
  if (llt.info() != Eigen::Success) throw InputError("kelm: the regularised kernel matrix is not positive definite");
  alpha_ = llt.solve(T).cast<float>();
}

void KernelRidgeClassifier::fit_blocks(const Eigen::MatrixXf& X, Eigen::MatrixXd& K) {
  const Eigen::Index n = X.rows();
  const std::vector<int> widths = widths_.empty() ? std::vector<int>{int(X.cols())} : widths_;
  const long total = std::accumulate(widths.begin(), widths.end(), 0L);
  if (total != X.cols() || *std::min_element(widths.begin(), widths.end()) < 1)
    throw InputError("kelm: blocks of " + std::to_string(total) + " values in all, the features have " +
                     std::to_string(X.cols()));
  int offset = 0, out = 0;
  for (int w : widths) {
    Block b;
    b.offset = offset, b.width = w, b.out = out;
    b.mean = X.middleCols(offset, w).colwise().mean().transpose();
    if (w > block_components_) {
      const Eigen::MatrixXf centred = X.middleCols(offset, w).rowwise() - b.mean.transpose();
      // The block's principal directions, largest variance first (eigenvalues come ascending).
      const Eigen::MatrixXd C = centred.cast<double>().transpose() * centred.cast<double>();
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(C);
      if (es.info() != Eigen::Success) throw InputError("kelm: a block's principal components did not converge");
      b.basis = es.eigenvectors().rightCols(block_components_).rowwise().reverse().transpose().cast<float>();
      b.mean_basis = b.basis * b.mean;
    } else {
      b.mean_basis = b.mean;
    }
    b.reduced = b.basis.size() ? block_components_ : w;
    offset += w, out += b.reduced;
    blocks_.push_back(std::move(b));
  }
  samples_.resize(n, out);
  for (const Block& b : blocks_) {
    const Eigen::MatrixXf centred = X.middleCols(b.offset, b.width).rowwise() - b.mean.transpose();
    if (b.basis.size())
      samples_.middleCols(b.out, b.reduced) = centred * b.basis.transpose();
    else
      samples_.middleCols(b.out, b.reduced) = centred;
  }
  block_sq_.resize(n, Eigen::Index(blocks_.size()));
  K = Eigen::MatrixXd::Zero(n, n);
  const double weight = 1.0 / double(blocks_.size());
  for (size_t k = 0; k < blocks_.size(); ++k) {
    Block& b = blocks_[k];
    block_sq_.col(Eigen::Index(k)) = samples_.middleCols(b.out, b.reduced).rowwise().squaredNorm();
    const Eigen::MatrixXd D = squared_distances(samples_.middleCols(b.out, b.reduced).cast<double>());
    b.gamma = relative_gamma(D, gamma_scale_);
    K += weight * (-double(b.gamma) * D).array().exp().matrix();
  }
}

void KernelRidgeClassifier::predict(const Eigen::VectorXf& x, Prediction& out) const {
  predict_columns(x.data(), 1, std::span<Prediction>(&out, 1));
}

void KernelRidgeClassifier::reduce_columns(const float* Z, int cols) const {
  const size_t r = size_t(samples_.cols());
  if (reduced_.size() < r * size_t(cols)) reduced_.resize(2 * r * size_t(cols));
  for (int j = 0; j < cols; ++j) {
    const float* x = Z + size_t(j) * size_t(input_dims_);
    float* z = reduced_.data() + size_t(j) * r;
    for (const Block& b : blocks_) {
      if (b.basis.size())
        multiply_columns(b.basis.data(), b.reduced, b.width, x + b.offset, 1, z + b.out);
      else
        std::copy(x + b.offset, x + b.offset + b.width, z + b.out);
      for (int i = 0; i < b.reduced; ++i) z[b.out + i] -= b.mean_basis(i);
    }
  }
}

void KernelRidgeClassifier::block_kernels(int cols) const {
  // Per block, the dot products of all columns with the block's training values in one pass.
  const size_t n = size_t(samples_.rows()), r = size_t(samples_.cols());
  std::fill(kernels_.begin(), kernels_.begin() + ptrdiff_t(n) * cols, 0.f);
  if (dots_.size() < n * size_t(cols)) dots_.resize(2 * n * size_t(cols));
  const float weight = 1.f / float(blocks_.size());
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    const size_t m = size_t(b.reduced);
    if (gathered_.size() < m * size_t(cols)) gathered_.resize(2 * m * size_t(cols));
    for (int j = 0; j < cols; ++j)
      std::copy_n(reduced_.data() + size_t(j) * r + size_t(b.out), m, gathered_.data() + size_t(j) * m);
    multiply_columns(samples_.data() + size_t(b.out) * n, int(n), int(m), gathered_.data(), cols, dots_.data());
    for (int j = 0; j < cols; ++j) {
      const float zz = Eigen::Map<const Eigen::VectorXf>(gathered_.data() + size_t(j) * m, Eigen::Index(m)).squaredNorm();
      const float* dot = dots_.data() + size_t(j) * n;
      float* kern = kernels_.data() + size_t(j) * n;
      for (size_t i = 0; i < n; ++i)
        kern[i] += weight * std::exp(-b.gamma * std::max(0.f, block_sq_(Eigen::Index(i), Eigen::Index(k)) + zz - 2 * dot[i]));
    }
  }
}

void KernelRidgeClassifier::predict_columns(const float* Z, int cols, std::span<Prediction> out) const {
  // One pass over the n x d training samples (2.8 MB for the default model) for all columns.
  const Eigen::Index n = samples_.rows(), d = samples_.cols();
  if (kernels_.size() < size_t(n) * size_t(cols)) kernels_.resize(size_t(n) * size_t(cols) * 2);
  if (!blocks_.empty()) {
    reduce_columns(Z, cols);
    block_kernels(cols);
  } else {
    multiply_columns(samples_.data(), int(n), int(d), Z, cols, kernels_.data());
    for (int j = 0; j < cols; ++j) {
      const float xx = Eigen::Map<const Eigen::VectorXf>(Z + j * d, d).squaredNorm();
      float* k = kernels_.data() + size_t(j) * size_t(n);
      for (Eigen::Index i = 0; i < n; ++i) k[i] = std::exp(-gamma_ * std::max(0.f, xx + sq_norms_(i) - 2 * k[i]));
    }
  }
  for (int j = 0; j < cols; ++j) {
    g_.noalias() = alpha_.transpose() * Eigen::Map<const Eigen::VectorXf>(kernels_.data() + size_t(j) * size_t(n), n);
    softmax_prediction(g_, kTemperature, out[size_t(j)]);
  }
}

void KernelRidgeClassifier::to_json(nlohmann::json& j) const {
  j["kind"] = "kelm";
  j["c"] = c_, j["gamma_scale"] = gamma_scale_, j["gamma"] = gamma_;
  j["kernel"] = blocks_.empty() ? "gaussian" : "blocks";
  if (!blocks_.empty()) {
    j["block_components"] = block_components_;
    nlohmann::json& bj = j["blocks"] = nlohmann::json::array();
    for (const Block& b : blocks_)
      bj.push_back({{"width", b.width}, {"gamma", b.gamma}, {"mean", json_io::matrix(b.mean)}, {"basis", json_io::matrix(b.basis)}});
  }
  j["samples"] = json_io::matrix(samples_);
  j["alpha"] = json_io::matrix(alpha_);
}

void KernelRidgeClassifier::from_json(const nlohmann::json& j) {
  const std::string w = "classifier";
  c_ = json_io::get<double>(j, "c", w);
  gamma_scale_ = json_io::get<double>(j, "gamma_scale", w);
  gamma_ = json_io::get<float>(j, "gamma", w);
  samples_ = json_io::read_matrix<Eigen::MatrixXf>(j, "samples", w);
  alpha_ = json_io::read_matrix<Eigen::MatrixXf>(j, "alpha", w);
  if (alpha_.rows() != samples_.rows() || alpha_.cols() < 1)
    throw InputError("model file: classifier.alpha: expected " + std::to_string(samples_.rows()) + " rows");
  if (!(gamma_ > 0)) throw InputError("model file: classifier.gamma: expected > 0");
  const std::string kernel = j.value("kernel", std::string("gaussian"));  // absent before the block kernel
  blocks_.clear();
  block_components_ = 0;
  input_dims_ = int(samples_.cols());
  sq_norms_ = samples_.rowwise().squaredNorm();
  if (kernel == "gaussian") return;
  if (kernel != "blocks") throw InputError("model file: classifier.kernel: expected gaussian or blocks");
  block_components_ = json_io::get<int>(j, "block_components", w);
  const auto& bj = json_io::field(j, "blocks", w);
  if (!bj.is_array() || bj.empty()) throw InputError("model file: classifier.blocks: expected a non-empty array");
  int offset = 0, out = 0;
  for (size_t k = 0; k < bj.size(); ++k) {
    const std::string where = "classifier.blocks[" + std::to_string(k) + "]";
    Block b;
    b.offset = offset, b.out = out;
    b.width = json_io::get<int>(bj[k], "width", where);
    b.gamma = json_io::get<float>(bj[k], "gamma", where);
    b.mean = json_io::read_matrix<Eigen::VectorXf>(bj[k], "mean", where);
    b.basis = json_io::read_matrix<Eigen::MatrixXf>(bj[k], "basis", where);
    if (b.width < 1 || b.mean.size() != b.width || (b.basis.size() && b.basis.cols() != b.width) || !(b.gamma > 0))
      throw InputError("model file: " + where + ": expected width >= 1, gamma > 0, " + std::to_string(b.width) +
                       " mean values and a basis of " + std::to_string(b.width) + " columns");
    b.reduced = b.basis.size() ? int(b.basis.rows()) : b.width;
    b.mean_basis = b.basis.size() ? Eigen::VectorXf(b.basis * b.mean) : b.mean;
    offset += b.width, out += b.reduced;
    blocks_.push_back(std::move(b));
  }
  if (out != samples_.cols())
    throw InputError("model file: classifier.blocks: " + std::to_string(out) + " reduced values, samples have " +
                     std::to_string(samples_.cols()));
  input_dims_ = offset;
  block_sq_.resize(samples_.rows(), Eigen::Index(blocks_.size()));
  for (size_t k = 0; k < blocks_.size(); ++k)
    block_sq_.col(Eigen::Index(k)) = samples_.middleCols(blocks_[k].out, blocks_[k].reduced).rowwise().squaredNorm();
}

}  // namespace actiond::recognition
