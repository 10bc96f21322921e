#pragma once
// Matrices and vectors in the model file: {"rows": R, "cols": C, "data": [row-major values]}.
// Reading checks the shape and names the field in the InputError.
#include "actiond/core/error.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace actiond::recognition::json_io {

template <class M>
nlohmann::json matrix(const M& m) {
  nlohmann::json j;
  j["rows"] = m.rows(), j["cols"] = m.cols();
  // Values as the double nearest to their float rounded to 7 significant digits: JSON then
  // prints them with at most 7 digits instead of the 17 of a widened float (halves the file).
  std::vector<double> data;
  data.reserve(size_t(m.size()));
  char buf[32];
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      std::snprintf(buf, sizeof buf, "%.7g", double(float(m(r, c))));
      data.push_back(std::strtod(buf, nullptr));
    }
  j["data"] = std::move(data);
  return j;
}

inline const nlohmann::json& field(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw InputError("model file: " + where + ": missing field \"" + key + "\"");
  return j.at(key);
}

template <class T>
T get(const nlohmann::json& j, const std::string& key, const std::string& where) {
  try {
    return field(j, key, where).get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError("model file: " + where + "." + key + ": wrong type (" + e.what() + ")");
  }
}

template <class M>
M read_matrix(const nlohmann::json& j, const std::string& key, const std::string& where) {
  const auto& m = field(j, key, where);
  const std::string name = where + "." + key;
  long rows = get<long>(m, "rows", name), cols = get<long>(m, "cols", name);
  const auto& data = field(m, "data", name);
  if (rows < 0 || cols < 0 || !data.is_array() || data.size() != size_t(rows * cols))
    throw InputError("model file: " + name + ": expected " + std::to_string(rows) + " x " + std::to_string(cols) +
                     " values");
  if constexpr (M::ColsAtCompileTime == 1) {
    if (cols != 1 && rows != 1) throw InputError("model file: " + name + ": expected a vector");
  }
  M out;
  if constexpr (M::ColsAtCompileTime == 1)
    out.resize(rows * cols);
  else
    out.resize(rows, cols);
  size_t i = 0;
  for (long r = 0; r < rows; ++r)
    for (long c = 0; c < cols; ++c, ++i) {
      if (!data[i].is_number()) throw InputError("model file: " + name + ": value " + std::to_string(i) + " is not a number");
      if constexpr (M::ColsAtCompileTime == 1)
        out(Eigen::Index(i)) = typename M::Scalar(data[i].get<double>());
      else
        out(r, c) = typename M::Scalar(data[i].get<double>());
    }
  return out;
}

}  // namespace actiond::recognition::json_io
