// Image lists of a descriptor (docs/dataset-yaml.md): a folder (natural sort of its image file names), a
// list file (.txt one name per line, .npy string array) or the image groups of a masks cache. Entries become
// cache keys: the file name with extension, without folders (the SegVLAD code keys its caches by
// os.listdir names).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "util/fs.h"

namespace vpr {

// The cache key of a list entry: everything after the last '/' (or '\\').
std::string ImageKey(std::string_view entry);
// File names whose extension (case-insensitive) is an image format: jpg jpeg png bmp tif tiff webp ppm pgm.
bool IsImageFileName(std::string_view name);
// Natural-sorted image file names of a folder (regular files, not starting with '.'). Throws when the
// folder does not exist, naming it and `what`.
std::vector<std::string> ListImageFolder(const fs::path& dir, std::string_view what);
// Entries of a .txt (one per line; blank lines and lines starting with '#' skipped) or .npy (1-D string
// array) list file, as written (may contain folders).
std::vector<std::string> ReadNameList(const fs::path& file, std::string_view what);
// Cache keys of entries; throws naming `what` and both entries when two entries have the same key.
std::vector<std::string> KeysOf(const std::vector<std::string>& entries, std::string_view what);
// The stem of a name: the key without its last extension ("a/b.c.jpg" -> "b.c").
std::string Stem(std::string_view name);

}  // namespace vpr
