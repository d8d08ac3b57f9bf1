#include "datasets/image_lists.h"

#include <algorithm>
#include <unordered_map>

#include "io/npy.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/log.h"
#include "util/natsort.h"
#include "util/strings.h"

namespace vpr {

std::string ImageKey(std::string_view entry) {
  const size_t p = entry.find_last_of("/\\");
  return std::string(p == std::string_view::npos ? entry : entry.substr(p + 1));
}

bool IsImageFileName(std::string_view name) {
  const size_t dot = name.find_last_of('.');
  if (dot == std::string_view::npos) return false;
  const std::string ext = ToLower(name.substr(dot + 1));
  static const char* kExt[] = {"jpg", "jpeg", "png", "bmp", "tif", "tiff", "webp", "ppm", "pgm"};
  return std::any_of(std::begin(kExt), std::end(kExt), [&](const char* e) { return ext == e; });
}

std::vector<std::string> ListImageFolder(const fs::path& dir, std::string_view what) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) ThrowInput("{}: image folder {} does not exist", what, dir.string());
  std::vector<std::string> names;
  size_t skipped = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.empty() || n[0] == '.') continue;
    if (!e.is_regular_file() && !e.is_symlink()) continue;
    if (!IsImageFileName(n)) {
      ++skipped;
      continue;
    }
    names.push_back(n);
  }
  // Non-image files (e.g. pose files or a README beside the images) are not part of the dataset.
  if (skipped) LogDebug("{}: {} non-image files in {} skipped", what, skipped, dir.string());
  NaturalSort(names);
  return names;
}

std::vector<std::string> ReadNameList(const fs::path& file, std::string_view what) {
  if (!PathExists(file)) ThrowInput("{}: image list {} does not exist", what, file.string());
  const std::string ext = ToLower(file.extension().string());
  if (ext == ".npy") {
    const py::NdArray a = LoadNpy(file);
    if (a.shape.size() != 1)
      ThrowInput("{}: image list {} must be a 1-D string array, got {} dimensions", what, file.string(), a.shape.size());
    return a.ToStrings(fmt::format("{} ({})", what, file.string()));
  }
  if (ext != ".txt" && ext != ".lst" && ext != ".list")
    ThrowConfig("{}: image list {} must be .txt or .npy (or a folder)", what, file.string());
  std::vector<std::string> out;
  for (const std::string& line : Split(ReadFile(file), '\n')) {
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    out.push_back(t);
  }
  return out;
}

std::vector<std::string> KeysOf(const std::vector<std::string>& entries, std::string_view what) {
  std::vector<std::string> keys;
  keys.reserve(entries.size());
  std::unordered_map<std::string, size_t> seen;
  for (size_t i = 0; i < entries.size(); ++i) {
    std::string k = ImageKey(entries[i]);
    auto [it, fresh] = seen.emplace(k, i);
    if (!fresh)
      ThrowInput("{}: entries {} ('{}') and {} ('{}') have the same cache key '{}' (caches are keyed by file name)",
                 what, it->second, entries[it->second], i, entries[i], k);
    keys.push_back(std::move(k));
  }
  return keys;
}

std::string Stem(std::string_view name) {
  std::string k = ImageKey(name);
  const size_t dot = k.find_last_of('.');
  if (dot != std::string::npos && dot > 0) k.resize(dot);
  return k;
}

}  // namespace vpr
