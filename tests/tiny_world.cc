#include "tiny_world.h"

#include <map>

#include "synth/synth.h"
#include "test_support.h"

namespace vpr::test {

const fs::path& TinyWorld(const std::string& folder) {
  static std::map<std::string, fs::path> worlds;
  auto [it, added] = worlds.emplace(folder, ProcessTempRoot() / folder);
  if (added) synth::WriteSynthDataset(synth::SynthOptions::Preset("tiny"), it->second);
  return it->second;
}

fs::path WriteTinyRunFile(const fs::path& file, const std::string& name, const std::string& variants) {
  WriteFileAtomic(file, "\nname: " + name +
                            "\ndataset: dataset.yaml\npipeline:\n  pca: {components: 16}\n  eval: {recall_at: [1, 5]}\n"
                            "variants:\n" + variants);
  return file;
}

RunFileOptions TinyRunOptions(const fs::path& config, const fs::path& world, const fs::path& out) {
  RunFileOptions o;
  o.config = config.string();
  o.data_root = world.string();
  o.out = out.string();
  return o;
}

}  // namespace vpr::test
