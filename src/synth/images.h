// False-colour pictures of a synthetic world's views (`vprbench synth` writes them as JPEG through OpenCV), so
// that qualitative pictures and the demo show images rather than placeholders. Each entity gets a fixed
// colour: sky light blue, ground grey-brown, facades and objects coloured by their prototype (shared
// prototypes look alike, as aliasing does in real streets), with a darker one-pixel outline between entities.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "synth/world.h"
#include "util/fs.h"

namespace vpr::synth {

// Where WriteViewImages puts the views of each split under a dataset folder.
fs::path DatabaseImageDir(const fs::path& out_dir);  // out_dir/images/db
fs::path QueryImageDir(const fs::path& out_dir);     // out_dir/images/queries

// The BGR colour of an entity (deterministic in the world).
std::array<uint8_t, 3> EntityColour(const World& world, int entity);
// One view as BGR pixels at the DINO input size ([height * width * 3], row-major).
std::vector<uint8_t> RenderViewBgr(const World& world, const View& view);
// Writes every view as JPEG (quality 90) into the two folders; returns the number of files written.
size_t WriteViewImages(const World& world, const fs::path& out_dir, int threads);

}  // namespace vpr::synth
