// Tensors saved with torch.save (zip format, torch >= 1.6): ARCHIVE/data.pkl (pickle protocol 2 with
// persistent ids naming storages) and ARCHIVE/data/KEY (raw little-endian storage bytes).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "util/fs.h"

namespace vpr {

struct TorchTensor {
  std::vector<int64_t> shape;
  std::string dtype;        // storage type of the file: "float32", "float64", "float16", "int64", ...
  std::vector<float> data;  // values converted to float32, C order (strides and offset applied)
};

TorchTensor LoadTorchTensor(const fs::path& path);
// Writes a float32 tensor exactly as torch.save does (stored zip, archive folder `archive_name`).
void SaveTorchTensor(const fs::path& path, const std::vector<int64_t>& shape, const std::vector<float>& data,
                     const std::string& archive_name = "archive");

}  // namespace vpr
