// Named enums: options are parsed once into enums (no string comparisons downstream). An enum opts in by
// specialising EnumNames<E> next to its definition:
//   template <> struct EnumNames<RankMethod> {
//     static constexpr std::pair<RankMethod, std::string_view> kNames[] = {{RankMethod::kSimw, "simw"}, ...};
//   };
// The first entry need not be the default; names are what YAML files, JSON results and canonical strings use.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "util/error.h"

namespace vpr {

template <typename E>
struct EnumNames;

template <typename E>
std::string_view EnumName(E value) {
  for (const auto& [v, name] : EnumNames<E>::kNames)
    if (v == value) return name;
  return "?";
}

template <typename E>
std::optional<E> TryParseEnum(std::string_view name) {
  for (const auto& [v, n] : EnumNames<E>::kNames)
    if (n == name) return v;
  return std::nullopt;
}

// "a, b, c": for error messages and help texts.
template <typename E>
std::string EnumChoices() {
  std::string out;
  for (const auto& [v, n] : EnumNames<E>::kNames) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

// Throws ConfigError "KEY: 'NAME' is not one of a, b, c".
template <typename E>
E ParseEnum(std::string_view name, std::string_view key) {
  if (auto v = TryParseEnum<E>(name)) return *v;
  ThrowConfig("{}: '{}' is not one of {}", key, name, EnumChoices<E>());
}

}  // namespace vpr
