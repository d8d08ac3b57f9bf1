// File helpers. Results and artefacts are written to a temporary file beside the target and renamed into
// place, so a killed run never leaves a half-written result that a later run would trust.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace vpr {

namespace fs = std::filesystem;

std::string ReadFile(const fs::path& path);  // a named error for a missing file, a folder or a read error

// fs::exists and fs::is_directory without the std::filesystem_error they throw for a name that is too long or a
// folder that cannot be searched: those become a named vpr::Error; "not there" is false, as before.
bool PathExists(const fs::path& path);
bool IsDirectory(const fs::path& path);
void WriteFileAtomic(const fs::path& path, std::string_view bytes);
void EnsureDir(const fs::path& dir);

// 64-bit FNV-1a, for short stable keys of configuration strings (artefact cache folders).
uint64_t Fnv1a64(std::string_view s);
std::string HexKey(std::string_view s);  // 16 hex digits of Fnv1a64

}  // namespace vpr
