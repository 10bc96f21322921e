#pragma once
// A choice among a few named settings (classifier type, pooling, ...) as an enum class whose
// names are written once, beside it, in enumerator order:
//   enum class Pooling { concat, pyramid, hog };
//   constexpr auto names(Pooling) { return name_list("concat", "pyramid", "hog"); }
// (found by argument-dependent lookup). The config's option table, the model
// file and error messages spell the choices through these two functions, so a name is parsed
// once at the boundary and the code compares enumerators, not strings.
#include "actiond/core/error.hpp"

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace actiond {

// The body of a `names` function: name_list("concat", "pyramid", "hog").
template <class... S>
constexpr std::array<std::string_view, sizeof...(S)> name_list(S... s) {
  return {std::string_view(s)...};
}

template <class E>
concept NamedEnum = std::is_enum_v<E> && requires(E e) {
  { names(e)[0] } -> std::convertible_to<std::string_view>;
};

template <NamedEnum E>
constexpr std::string_view enum_name(E e) {
  return names(E{})[std::size_t(e)];
}

template <NamedEnum E>
constexpr std::optional<E> parse_enum(std::string_view name) {
  const auto all = names(E{});
  for (std::size_t i = 0; i < all.size(); ++i)
    if (all[i] == name) return E(i);
  return std::nullopt;
}

// The names in order, e.g. for "'x' is not one of a, b, c".
template <NamedEnum E>
std::vector<std::string> enum_names() {
  std::vector<std::string> out;
  for (std::string_view n : names(E{})) out.emplace_back(n);
  return out;
}

// "a, b, c": for "'x' is not one of a, b, c".
template <NamedEnum E>
std::string enum_names_text() {
  std::string out;
  for (std::string_view n : names(E{})) (out += out.empty() ? "" : ", ") += n;
  return out;
}

// The choice called `name`, or an InputError "WHAT: 'name' is not one of a, b, c" (at a boundary:
// a model file, a tool's argument).
template <NamedEnum E>
E parse_choice(std::string_view name, const std::string& what) {
  if (const auto e = parse_enum<E>(name)) return *e;
  throw InputError(what + ": '" + std::string(name) + "' is not one of " + enum_names_text<E>());
}

}  // namespace actiond
