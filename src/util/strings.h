#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace vpr {

std::vector<std::string> Split(std::string_view s, char sep);
std::string Trim(std::string_view s);
std::string ToLower(std::string_view s);
std::string Join(const std::vector<std::string>& parts, std::string_view sep);
bool StartsWith(std::string_view s, std::string_view prefix);
bool EndsWith(std::string_view s, std::string_view suffix);

// Strict number parsing: the whole string must be a number; `what` names the value in the error message.
double ParseDouble(std::string_view s, std::string_view what);
long long ParseInt(std::string_view s, std::string_view what);

// Human-readable byte counts (for storage figures in reports).
std::string FormatBytes(double bytes);
// "8G", "512M", "1.5GiB", "4096" (bytes): K/M/G/T (optionally KiB/MiB/GiB/TiB or KB/MB/GB/TB) are powers of
// 1024; the result is in bytes, > 0. Errors name `what` and the text.
long long ParseMemorySize(std::string_view s, std::string_view what);

}  // namespace vpr
