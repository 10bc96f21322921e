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
  if (widths_.empty())
    throw InputError("kelm: kelm_kernel = \"blocks\" compares the pooling's blocks, which a PCA of the whole vector "
                     "mixes: set recognition.classifier.pca_variance = 0 (each block is reduced on its own, "
                     "kelm_block_components)");
  const long total = std::accumulate(widths_.begin(), widths_.end(), 0L);
  if (total != X.cols() || *std::min_element(widths_.begin(), widths_.end()) < 1)
    throw InputError("kelm: blocks of " + std::to_string(total) + " values in all, the features have " +
                     std::to_string(X.cols()));
  int reduced_total = 0;
  for (int w : widths_) reduced_total += std::min(w, block_components_);
  samples_.resize(n, reduced_total);
  block_sq_.resize(n, Eigen::Index(widths_.size()));
  K = Eigen::MatrixXd::Zero(n, n);
  const double weight = 1.0 / double(widths_.size());
  int offset = 0, out = 0;
  for (int w : widths_) {
    Block b;
    b.offset = offset, b.width = w, b.out = out, b.reduced = std::min(w, block_components_);
    b.pca.mean = X.middleCols(offset, w).colwise().mean().transpose();
    const Eigen::MatrixXf centred = X.middleCols(offset, w).rowwise() - b.pca.mean.transpose();
    if (w > block_components_) {
      // The block's principal directions, largest variance first (eigenvalues come ascending).
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(centred.cast<double>().transpose() * centred.cast<double>());
      if (es.info() != Eigen::Success) throw InputError("kelm: a block's principal components did not converge");
      b.pca.components = es.eigenvectors().rightCols(b.reduced).rowwise().reverse().transpose().cast<float>();
      b.pca.prepare();
      samples_.middleCols(out, b.reduced) = centred * b.pca.components.transpose();
    } else {
      samples_.middleCols(out, b.reduced) = centred;
    }
    const size_t k = blocks_.size();
    block_sq_.col(Eigen::Index(k)) = samples_.middleCols(out, b.reduced).rowwise().squaredNorm();
    const Eigen::MatrixXd D = squared_distances(samples_.middleCols(out, b.reduced).cast<double>());
    b.gamma = relative_gamma(D, gamma_scale_);
    K += weight * (-double(b.gamma) * D).array().exp().matrix();
    offset += w, out += b.reduced;
    blocks_.push_back(std::move(b));
  }
}

void KernelRidgeClassifier::predict(const Eigen::VectorXf& x, Prediction& out) const {
  predict_columns(x.data(), 1, std::span<Prediction>(&out, 1));
}

void KernelRidgeClassifier::reduce_columns(const float* Z, int cols) const {
  const size_t r = size_t(samples_.cols());
  if (reduced_.size() < r * size_t(cols)) reduced_.resize(2 * r * size_t(cols));
  for (const Block& b : blocks_)
    for (int j = 0; j < cols; ++j) {
      const float* x = Z + size_t(j) * size_t(input_dims_) + b.offset;
      float* z = reduced_.data() + size_t(b.out) * size_t(cols) + size_t(j) * size_t(b.reduced);
      if (b.pca.enabled()) {
        b.pca.project_columns(x, 1, z);
      } else {
        for (int i = 0; i < b.width; ++i) z[i] = x[i] - b.pca.mean(i);
      }
    }
}

void KernelRidgeClassifier::block_kernels(int cols) const {
  // Per block, the dot products of all columns with the block's training values in one pass.
  const size_t n = size_t(samples_.rows());
  std::fill(kernels_.begin(), kernels_.begin() + ptrdiff_t(n) * cols, 0.f);
  if (dots_.size() < n * size_t(cols)) dots_.resize(2 * n * size_t(cols));
  const float weight = 1.f / float(blocks_.size());
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const Block& b = blocks_[k];
    const size_t m = size_t(b.reduced);
    const float* z = reduced_.data() + size_t(b.out) * size_t(cols);
    multiply_columns(samples_.data() + size_t(b.out) * n, int(n), int(m), z, cols, dots_.data());
    const float* sq = block_sq_.col(Eigen::Index(k)).data();
    for (int j = 0; j < cols; ++j) {
      const float zz = Eigen::Map<const Eigen::VectorXf>(z + size_t(j) * m, Eigen::Index(m)).squaredNorm();
      const float* dot = dots_.data() + size_t(j) * n;
      float* kern = kernels_.data() + size_t(j) * n;
      for (size_t i = 0; i < n; ++i) kern[i] += weight * std::exp(-b.gamma * std::max(0.f, sq[i] + zz - 2 * dot[i]));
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
  j["kernel"] = json_io::name(blocks_.empty() ? KelmKernel::gaussian : KelmKernel::blocks);
  if (!blocks_.empty()) {
    j["block_components"] = block_components_;
    nlohmann::json& bj = j["blocks"] = nlohmann::json::array();
    for (const Block& b : blocks_)
      bj.push_back({{"width", b.width}, {"gamma", b.gamma}, {"mean", json_io::matrix(b.pca.mean)},
                    {"basis", json_io::matrix(b.pca.components)}});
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
  const KelmKernel kernel =  // absent before the block kernel
      j.contains("kernel") ? json_io::get<KelmKernel>(j, "kernel", w) : KelmKernel::gaussian;
  blocks_.clear();
  block_components_ = 0;
  input_dims_ = int(samples_.cols());
  sq_norms_ = samples_.rowwise().squaredNorm();
  if (kernel == KelmKernel::gaussian) return;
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
    b.pca.mean = json_io::read_matrix<Eigen::VectorXf>(bj[k], "mean", where);
    b.pca.components = json_io::read_matrix<Eigen::MatrixXf>(bj[k], "basis", where);
    if (b.width < 1 || b.pca.mean.size() != b.width || (b.pca.components.size() && b.pca.components.cols() != b.width) ||
        !(b.gamma > 0))
      throw InputError("model file: " + where + ": expected width >= 1, gamma > 0, " + std::to_string(b.width) +
                       " mean values and a basis of " + std::to_string(b.width) + " columns");
    b.reduced = b.pca.enabled() ? b.pca.dims() : b.width;
    if (b.pca.enabled()) b.pca.prepare();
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
