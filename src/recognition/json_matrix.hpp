#pragma once
// Matrices and vectors in the model file: {"rows": R, "cols": C, "data": row-major values}.
// Reading checks the shape and names the field in the InputError.
#include "actiond/core/error.hpp"
#include "actiond/core/named_enum.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace actiond::recognition::json_io {

// Written as a CBOR byte string of row-major little-endian float32 (the model file is CBOR: a few
// kilobytes of structure around raw float blocks, so loading does not build a JSON node per value).
template <class M>
nlohmann::json matrix(const M& m) {
  static_assert(std::endian::native == std::endian::little, "model files are little-endian");
  nlohmann::json j;
  j["rows"] = m.rows(), j["cols"] = m.cols();
  std::vector<std::uint8_t> bytes(size_t(m.size()) * sizeof(float));
  size_t i = 0;
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c, i += sizeof(float)) {
      const float v = float(m(r, c));
      std::memcpy(bytes.data() + i, &v, sizeof v);
    }
  j["data"] = nlohmann::json::binary(std::move(bytes));
  return j;
}

inline const nlohmann::json& field(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw InputError("model file: " + where + ": missing field \"" + key + "\"");
  return j.at(key);
}

// A choice (named_enum.hpp) is written by its name, never by its number.
template <NamedEnum E>
std::string name(E e) {
  return std::string(enum_name(e));
}
template <NamedEnum E>
E choice(const nlohmann::json& v, const std::string& where) {
  if (!v.is_string()) throw InputError("model file: " + where + ": expected one of " + enum_names_text<E>() + ", got " + v.dump());
  return parse_choice<E>(v.get<std::string>(), "model file: " + where);
}

template <class T>
T get(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if constexpr (NamedEnum<T>) return choice<T>(field(j, key, where), where + "." + key);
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
  // Binary: raw float32 (CBOR model files); an array: the values of a JSON model file (before CBOR).
  const size_t n = data.is_binary() ? data.get_binary().size() / sizeof(float) : data.size();
  if (rows < 0 || cols < 0 || !(data.is_array() || data.is_binary()) || n != size_t(rows * cols) ||
      (data.is_binary() && data.get_binary().size() % sizeof(float) != 0))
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
  auto value = [&](size_t i) -> double {
    if (data.is_binary()) {
      float v;
      std::memcpy(&v, data.get_binary().data() + i * sizeof(float), sizeof v);
      if (!std::isfinite(v)) throw InputError("model file: " + name + ": value " + std::to_string(i) + " is not finite");
      return v;
    }
    if (!data[i].is_number()) throw InputError("model file: " + name + ": value " + std::to_string(i) + " is not a number");
    return data[i].get<double>();
  };
  size_t i = 0;
  for (long r = 0; r < rows; ++r)
    for (long c = 0; c < cols; ++c, ++i) {
      if constexpr (M::ColsAtCompileTime == 1)
        out(Eigen::Index(i)) = typename M::Scalar(value(i));
      else
        out(r, c) = typename M::Scalar(value(i));
    }
  return out;
}

}  // namespace actiond::recognition::json_io
