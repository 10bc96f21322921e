#include "actiond/recognition/classifier.hpp"

#include "actiond/core/error.hpp"
#include "actiond/recognition/collaborative_representation.hpp"
#include "actiond/recognition/gaussian_mixture.hpp"
#include "actiond/recognition/kernel_ridge.hpp"
#include "actiond/recognition/linear_discriminant.hpp"
#include "actiond/recognition/linear_svm.hpp"
#include "actiond/recognition/nearest_neighbour.hpp"
#include "json_matrix.hpp"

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
  switch (p.type) {
    case ClassifierType::nn: return std::make_unique<NearestNeighbourClassifier>(1, p.metric, p.mahalanobis_shrinkage);
    case ClassifierType::knn: return std::make_unique<NearestNeighbourClassifier>(p.k, p.metric, p.mahalanobis_shrinkage);
    case ClassifierType::gmm: return std::make_unique<GaussianMixtureClassifier>(p);
    case ClassifierType::lda: return std::make_unique<LinearDiscriminantClassifier>(p.mahalanobis_shrinkage);
    case ClassifierType::crc: return std::make_unique<CollaborativeRepresentationClassifier>(p.crc_lambda);
    case ClassifierType::svm: return std::make_unique<LinearSvmClassifier>(p.svm_c, p.svm_iterations, p.seed);
    case ClassifierType::kelm:
      return std::make_unique<KernelRidgeClassifier>(p.kelm_c, p.kelm_gamma,
                                                     p.kelm_kernel == KelmKernel::blocks ? p.kelm_block_components : 0);
  }
  throw InputError("recognition.classifier.type: not a classifier");
}

std::unique_ptr<Classifier> classifier_from_json(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("kind") || !j["kind"].is_string())
    throw InputError("model file: classifier: missing \"kind\"");
  std::unique_ptr<Classifier> c;
  switch (json_io::choice<ClassifierType>(j["kind"], "classifier.kind")) {
    case ClassifierType::nn:
    case ClassifierType::knn: c = std::make_unique<NearestNeighbourClassifier>(); break;
    case ClassifierType::gmm: c = std::make_unique<GaussianMixtureClassifier>(); break;
    case ClassifierType::lda: c = std::make_unique<LinearDiscriminantClassifier>(); break;
    case ClassifierType::crc: c = std::make_unique<CollaborativeRepresentationClassifier>(); break;
    case ClassifierType::svm: c = std::make_unique<LinearSvmClassifier>(); break;
    case ClassifierType::kelm: c = std::make_unique<KernelRidgeClassifier>(); break;
  }
  c->from_json(j);
  return c;
}

}  // namespace actiond::recognition
