// .npy files (format versions 1-3): plain arrays and object arrays (whose payload is a pickle, read with the
// restricted unpickler of pickle.h).
#pragma once

#include "io/pickle.h"

namespace vpr {

py::NdArray LoadNpy(const fs::path& path);
// The same from bytes in memory (e.g. a member of an .npz archive read with io/zip.h); `source` names it in
// error messages.
py::NdArray ParseNpy(std::string_view bytes, const std::string& source);
void SaveNpy(const fs::path& path, const py::NdArray& array);

}  // namespace vpr
