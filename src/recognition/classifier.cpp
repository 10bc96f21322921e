#include "actiond/recognition/classifier.hpp"

#include "actiond/core/error.hpp"
#include "actiond/recognition/collaborative_representation.hpp"
#include "actiond/recognition/gaussian_mixture.hpp"
#include "actiond/recognition/kernel_ridge.hpp"
#include "actiond/recognition/linear_discriminant.hpp"
#include "actiond/recognition/linear_svm.hpp"
#include "actiond/recognition/nearest_neighbour.hpp"

#include <nlohmann/json.hpp>

namespace actiond::recognition {

void softmax_prediction(const Eigen::VectorXf& g, float temperature, Prediction& out) {
  Eigen::Index best = 0;
  const float top = g.maxCoeff(&best);
  out.scores = ((g.array() - top) / temperature).exp();
  out.scores /= out.scores.sum();
  out.label = int(best);
  out.confidence = out.scores(best);
}

void Classifier::predict_columns(const float* Z, int cols, std::span<Prediction> out) const {
  const Eigen::Index d = dims();
  for (int j = 0; j < cols; ++j) {
    column_ = Eigen::Map<const Eigen::VectorXf>(Z + j * d, d);
    predict(column_, out[size_t(j)]);
  }
}

std::unique_ptr<Classifier> make_classifier(const ClassifierParams& p) {
  if (p.type == "nn") return std::make_unique<NearestNeighbourClassifier>(1, p.metric, p.mahalanobis_shrinkage);
  if (p.type == "knn") return std::make_unique<NearestNeighbourClassifier>(p.k, p.metric, p.mahalanobis_shrinkage);
  if (p.type == "gmm") return std::make_unique<GaussianMixtureClassifier>(p);
  if (p.type == "lda") return std::make_unique<LinearDiscriminantClassifier>(p.mahalanobis_shrinkage);
  if (p.type == "crc") return std::make_unique<CollaborativeRepresentationClassifier>(p.crc_lambda);
  if (p.type == "svm") return std::make_unique<LinearSvmClassifier>(p.svm_c, p.svm_iterations, p.seed);
  if (p.type == "kelm") {
    if (p.kelm_kernel != "gaussian" && p.kelm_kernel != "blocks")
      throw InputError("recognition.classifier.kelm_kernel: expected gaussian or blocks, got \"" + p.kelm_kernel + "\"");
    return std::make_unique<KernelRidgeClassifier>(p.kelm_c, p.kelm_gamma, p.kelm_kernel == "blocks" ? p.kelm_block_components : 0);
  }
  throw InputError("recognition.classifier.type: expected nn, knn, gmm, lda, crc, svm or kelm, got \"" + p.type + "\"");
}

std::unique_ptr<Classifier> classifier_from_json(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("kind") || !j["kind"].is_string())
    throw InputError("model file: classifier: missing \"kind\"");
  const std::string kind = j["kind"];
  std::unique_ptr<Classifier> c;
  if (kind == "nn" || kind == "knn")
    c = std::make_unique<NearestNeighbourClassifier>();
  else if (kind == "gmm")
    c = std::make_unique<GaussianMixtureClassifier>();
  else if (kind == "lda")
    c = std::make_unique<LinearDiscriminantClassifier>();
  else if (kind == "crc")
    c = std::make_unique<CollaborativeRepresentationClassifier>();
  else if (kind == "svm")
    c = std::make_unique<LinearSvmClassifier>();
  else if (kind == "kelm")
    c = std::make_unique<KernelRidgeClassifier>();
  else
    throw InputError("model file: classifier.kind: expected nn, knn, gmm, lda, crc, svm or kelm, got \"" + kind + "\"");
  c->from_json(j);
  return c;
}

}  // namespace actiond::recognition
