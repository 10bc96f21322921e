#pragma once
// Confusion matrix and the figures of thesis Tables 6.2-6.4: per-class precision and recall,
// accuracy, mean precision; as text, JSON, and an SVG picture.
#include <nlohmann/json_fwd.hpp>

#include <string>
#include <vector>

namespace actiond::recognition {

struct ConfusionMatrix {
  std::vector<std::string> classes;
  std::vector<std::vector<int>> counts;  // [truth][predicted]

  explicit ConfusionMatrix(std::vector<std::string> names = {});
  void add(int truth, int predicted);
  int total() const;
  double accuracy() const;
  double precision(int c) const;  // 0 when the class was never predicted
  double recall(int c) const;
  double mean_precision() const;  // over classes
  double mean_recall() const;
  std::string text() const;  // rows = truth, columns = predicted, fractions of each row
  void to_json(nlohmann::json& j) const;
  std::string svg(const std::string& title) const;
};

}  // namespace actiond::recognition
