#pragma once
// Kernel ridge regression onto the classes ("kelm": the kernel extreme learning machine of Huang
// et al. 2012, which Chen, Jafari and Kehtarnavaz 2015 put on depth motion maps), after
// normalisation and PCA. With the Gaussian kernel k(a, b) = exp(-gamma |a - b|^2) over the n
// training samples, the outputs for x are g(x) = k(x, X) (K + I / C)^-1 T, where T holds +1 for
// a sample's class and -1 for the others: one regression per class, solved together. Unlike the
// linear classifiers, a class may occupy several separate regions (an action done in two styles
// by the training people).
//
// gamma = kelm_gamma / (the mean squared distance between training samples), so that the
// setting does not depend on the features' scale. Cost: the n x n system once at fit time; a
// query costs n distances (n d flops) and an n x classes product.
// Scores: softmax of g / kTemperature (g near +1 for the winner, -1 for the rest).
//
// Block kernel (kelm_kernel = "blocks"): the feature vector is made of blocks (set_blocks: the
// DMM-HOG of each part of the window in each view, then the motion profile) and the kernel is the
// mean of one Gaussian kernel per block, each with its own gamma from that block's mean squared
// distance. One Gaussian over the whole vector is the product of the blocks' kernels: a single
// view or part that differs from every training sample (another person's style of one stroke)
// takes the similarity to zero; in the mean it costs its share only, and a short block (the
// profile) weighs as much as a long one. Each block's distances are measured over its first
// block_components principal components (a block with fewer values keeps them all, centred), so
// that the model stays small and a query costs about n x blocks x components flops; the blocks
// are reduced here since a PCA of the whole vector would mix them.
#include "actiond/recognition/classifier.hpp"
#include "actiond/recognition/pca.hpp"

namespace actiond::recognition {

class KernelRidgeClassifier : public Classifier {
 public:
  static constexpr float kTemperature = 0.1f;
  // block_components > 0: the block kernel.
  explicit KernelRidgeClassifier(double c = 100.0, double gamma = 1.0, int block_components = 0)
      : c_(c), gamma_scale_(gamma), block_components_(block_components) {}

  std::string kind() const override { return "kelm"; }
  void set_blocks(const std::vector<int>& widths) override;
  std::vector<int> blocks() const override;
  void fit(const Eigen::MatrixXf& X, const std::vector<int>& y, int classes) override;
  void predict(const Eigen::VectorXf& x, Prediction& out) const override;
  void predict_columns(const float* Z, int cols, std::span<Prediction> out) const override;
  int dims() const override { return input_dims_; }
  void to_json(nlohmann::json& j) const override;
  void from_json(const nlohmann::json& j) override;

 private:
  struct Block {
    int offset = 0, width = 0;  // values [offset, offset + width) of the input
    int out = 0, reduced = 0;   // columns [out, out + reduced) of samples_
    Pca pca;                    // the block's mean and principal directions; no components: the values, centred
    float gamma = 1.f;
  };
  void fit_blocks(const Eigen::MatrixXf& X, Eigen::MatrixXd& K);
  // reduced_ = each block's reduced values of all columns, block by block (block b's column j at
  // b.out * cols + j * b.reduced), so that each block's products with its training values are one call.
  void reduce_columns(const float* Z, int cols) const;
  void block_kernels(int cols) const;  // kernels_ from reduced_ (block kernel)

  double c_, gamma_scale_;
  int block_components_;
  int input_dims_ = 0;
  float gamma_ = 1.f;           // of the kernel, from gamma_scale_ at fit time
  std::vector<int> widths_;     // set_blocks
  std::vector<Block> blocks_;   // block kernel: fitted blocks (empty: one Gaussian)
  Eigen::MatrixXf samples_;     // n x d (block kernel: the reduced values)
  Eigen::VectorXf sq_norms_;    // |x_i|^2
  Eigen::MatrixXf block_sq_;    // block kernel: n x blocks, |x_i,b|^2
  Eigen::MatrixXf alpha_;       // n x classes: (K + I / C)^-1 T
  mutable Eigen::VectorXf g_;
  mutable std::vector<float> kernels_;  // predict_columns: n x cols, grown only (no allocation per frame)
  mutable std::vector<float> reduced_, dots_;  // block kernel's scratch, grown only
};

}  // namespace actiond::recognition
