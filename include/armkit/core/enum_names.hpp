#pragma once
/// @file
/// Name tables for enums: one constant array per enum gives both directions, value → name for
/// `to_string` and name → value for the parsers, so the two cannot drift apart. The lookups are
/// linear scans of a few entries: no allocation, usable in a control loop.
///
/// @code
/// constexpr EnumName<Color> kColorNames[] = {{Color::kRed, "red"}, {Color::kGreen, "green"}};
/// const char* to_string(Color c) { return enum_name(kColorNames, c, "unknown"); }
/// std::optional<Color> color_from_string(std::string_view s) { return enum_from_name(kColorNames, s); }
/// @endcode

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace armkit {

/// One entry of a name table: an enumerator and its name (a string literal).
template <class E>
struct EnumName {
  E value;
  const char* name;
};

/// The name of `value`: that of its first entry in `table`, or `fallback` where `table` has none
/// (a value cast from an integer that no enumerator has).
template <class E, std::size_t N>
constexpr const char* enum_name(const EnumName<E> (&table)[N], E value, const char* fallback) {
  for (const EnumName<E>& e : table)
    if (e.value == value) return e.name;
  return fallback;
}

/// The value whose entry in `table` is named `name` (exact, case-sensitive), or nullopt.
template <class E, std::size_t N>
constexpr std::optional<E> enum_from_name(const EnumName<E> (&table)[N], std::string_view name) {
  for (const EnumName<E>& e : table)
    if (name == e.name) return e.value;
  return std::nullopt;
}

/// The names of `table` in its order as a list for messages: "a", "a or b", "a, b or c".
template <class E, std::size_t N>
std::string enum_names_text(const EnumName<E> (&table)[N]) {
  std::string text;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) text += i + 1 < N ? ", " : " or ";
    text += table[i].name;
  }
  return text;
}

}  // namespace armkit
