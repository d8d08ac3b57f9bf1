#include "util/strings.h"

#include <cctype>
#include <cmath>
#include <charconv>
#include <cstdlib>

#include "util/error.h"

namespace vpr {

std::vector<std::string> Split(std::string_view s, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t p = s.find(sep, start);
    if (p == std::string_view::npos) {
      out.emplace_back(s.substr(start));
      return out;
    }
    out.emplace_back(s.substr(start, p - start));
    start = p + 1;
  }
}

std::string Trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

std::string ToLower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string Join(const std::vector<std::string>& parts, std::string_view sep) {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) {
    if (i) out += sep;
    out += parts[i];
  }
  return out;
}

bool StartsWith(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }
bool EndsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

double ParseDouble(std::string_view s, std::string_view what) {
  const std::string t = Trim(s);
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (t.empty() || end != t.c_str() + t.size()) ThrowInput("{}: '{}' is not a number", what, t);
  return v;
}

long long ParseInt(std::string_view s, std::string_view what) {
  const std::string t = Trim(s);
  long long v = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || ptr != t.data() + t.size()) ThrowInput("{}: '{}' is not an integer", what, t);
  return v;
}

long long ParseMemorySize(std::string_view s, std::string_view what) {
  const std::string t = ToLower(Trim(s));
  size_t end = 0;
  while (end < t.size() && (std::isdigit(static_cast<unsigned char>(t[end])) || t[end] == '.')) ++end;
  const std::string unit_text = Trim(t.substr(end));
  std::string_view unit = unit_text;
  if (unit.size() > 2 && EndsWith(unit, "ib"))
    unit.remove_suffix(2);
  else if (unit.size() > 1 && EndsWith(unit, "b"))
    unit.remove_suffix(1);
  const std::string_view units = "kmgt";
  const size_t power = unit.empty() || unit == "b" ? 0 : unit.size() == 1 ? units.find(unit[0]) + 1 : 0;
  if (end == 0 || (!unit.empty() && unit != "b" && (unit.size() != 1 || units.find(unit[0]) == std::string::npos)))
    ThrowConfig("{} '{}': expected a size such as 8G, 512M or 4096 (bytes)", what, s);
  const double v = ParseDouble(t.substr(0, end), what) * std::pow(1024.0, static_cast<double>(power));
  if (!(v >= 1.0) || v > 9.0e18) ThrowConfig("{} '{}': the size must be at least 1 byte and below 8 EiB", what, s);
  return static_cast<long long>(v);
}

std::string FormatBytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  int u = 0;
  while (bytes >= 1024.0 && u < 4) {
    bytes /= 1024.0;
    ++u;
  }
  return fmt::format("{:.{}f} {}", bytes, u == 0 ? 0 : 2, units[u]);
}

}  // namespace vpr
