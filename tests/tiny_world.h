// The tiny synthetic world and run files on it, shared by the tests that run cells end to end (experiment, viz).
#pragma once

#include <string>

#include "experiment/run_file.h"
#include "util/fs.h"

namespace vpr::test {

// The synth preset "tiny" written once per test process into ProcessTempRoot() / folder; tests give folders of
// their own so that none sees another's artefacts.
const fs::path& TinyWorld(const std::string& folder);

// Writes the run file `file`: `name`, dataset.yaml, a PCA of 16 components, Recall@1 and @5, and `variants` (YAML
// list items, "  - label: ..." each). Returns `file`.
fs::path WriteTinyRunFile(const fs::path& file, const std::string& name, const std::string& variants);

// Options running `config` on `world` into `out` (other fields at their defaults).
RunFileOptions TinyRunOptions(const fs::path& config, const fs::path& world, const fs::path& out);

}  // namespace vpr::test
