// core/enum_names.h — one table of spellings per mode-like enum, shared by the config file, the
// command line and messages, so a mode is compared as an enum and written as its name.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace periscope::core {

// The spellings of an enum's values, as the config file, the command line and messages write
// them: each part declares one table per mode-like enum next to its config struct.
template <class E, std::size_t N>
using EnumNames = std::array<std::pair<std::string_view, E>, N>;

// The spelling of `v`; empty if the table lacks it.
template <class E, std::size_t N>
constexpr std::string_view enumName(const EnumNames<E, N>& names, E v) {
  for (const auto& [n, e] : names)
    if (e == v) return n;
  return {};
}
// The value spelled `name`, if the table has it.
template <class E, std::size_t N>
constexpr std::optional<E> enumValue(const EnumNames<E, N>& names, std::string_view name) {
  for (const auto& [n, e] : names)
    if (n == name) return e;
  return std::nullopt;
}
// Every spelling, in table order (for CLI11's IsMember and for messages).
template <class E, std::size_t N>
std::vector<std::string> enumSpellings(const EnumNames<E, N>& names) {
  std::vector<std::string> out;
  for (const auto& [n, e] : names) out.emplace_back(n);
  return out;
}

}  // namespace periscope::core
