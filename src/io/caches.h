// Readers and writers for the SegVLAD cache files (SPEC 1.1, 1.2):
//   {dataset}_{r|q}_masks_{width_sam}.h5 : IMAGE/masks/J/{segmentation,area,bbox,predicted_iou,...}
//   {dataset}_{r|q}_dino_{width}.h5      : IMAGE/ift_dino float32 [1, D, h, w]
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "io/hdf5.h"

namespace vpr {

// SAM's per-mask record; only `segmentation` is used by the pipeline.
struct MaskMeta {
  int64_t area = 0;
  std::array<double, 4> bbox{};        // XYWH
  double predicted_iou = 0, stability_score = 0;
  std::array<double, 2> point_coords{};
  std::array<double, 4> crop_box{};    // XYWH
};

struct ImageMasks {
  std::string image;
  int height = 0, width = 0;             // SAM resolution of every mask
  std::vector<std::string> keys;         // mask keys in natural order (the segment order)
  std::vector<uint8_t> bits;             // [S, height, width] 0/1
  std::vector<MaskMeta> meta;            // filled when read with meta
  size_t count() const { return keys.size(); }
  const uint8_t* mask(size_t s) const { return bits.data() + s * static_cast<size_t>(height) * width; }
};

class MaskCache {
 public:
  explicit MaskCache(const fs::path& path);
  const fs::path& path() const { return file_.path(); }
  std::vector<std::string> ImageNames() const;  // top-level groups, natural order
  bool Has(const std::string& image) const;
  size_t CountMasks(const std::string& image) const;
  // Throws naming the file, the HDF5 path and the image for a missing group, a non-2-D mask, masks of
  // different sizes, or (when expected_h/w > 0) a size other than the configured SAM size.
  // Reads only the `segmentation` datasets (and, with meta, the record fields); contiguous masks are copied
  // with pread(2) after the HDF5 lock is released.
  ImageMasks Read(const std::string& image, bool with_meta = false, int expected_h = 0, int expected_w = 0) const;

 private:
  // Mask s must be 2-D and of the size of the first mask (or of expected_h x expected_w when given).
  void CheckMaskShape(const h5::DatasetInfo& info, const std::string& p, size_t s, ImageMasks& out, int expected_h,
                      int expected_w) const;
  MaskMeta ReadMeta(const std::string& mask_group) const;
  h5::File file_;
};

struct FeatureGrid {
  std::string image;
  int h = 0, w = 0, dim = 0;
  std::vector<float> data;  // [h*w, dim] patch-major (row-major patch index i*w + j)
  const float* patch(size_t p) const { return data.data() + p * dim; }
};

class FeatureCache {
 public:
  explicit FeatureCache(const fs::path& path, std::string dataset_name = "ift_dino");
  const fs::path& path() const { return file_.path(); }
  std::vector<std::string> ImageNames() const;
  bool Has(const std::string& image) const;
  // [D, h, w] of an image without reading the values.
  std::array<int64_t, 3> Shape(const std::string& image) const;
  // Reads and transposes to patch-major. Throws for a missing image, a shape other than [1, D, h, w], a grid
  // other than expected_h x expected_w or a D other than expected_dim (when > 0), and NaN/Inf values (naming
  // the image, the patch and the channel).
  // Unfiltered native float32 values are copied with pread(2) after the HDF5 lock is released: chunk by chunk
  // straight into patch-major order, or contiguous and then transposed.
  FeatureGrid Read(const std::string& image, int expected_h = 0, int expected_w = 0, int expected_dim = 0) const;

 private:
  // Opens the image's feature dataset after checking it exists and is float [1, D, h, w] (named errors).
  h5::Id OpenChecked(const std::string& image, h5::DatasetInfo* info) const;
  void ReadChunks(const h5::RawLayout& raw, const std::string& dataset_path, FeatureGrid& g) const;
  [[noreturn]] void ThrowNonFinite(const FeatureGrid& g) const;
  std::string dataset_name_;
  h5::File file_;
};

// Writers producing the layout (and the HDF5 types) h5py writes, for synthetic data and tests.
class MaskCacheWriter {
 public:
  explicit MaskCacheWriter(const fs::path& path);
  // bits: [S, h, w] 0/1. meta may be empty (then area/bbox/... are derived from the mask like SAM does).
  void Add(const std::string& image, int h, int w, const std::vector<uint8_t>& bits,
           const std::vector<MaskMeta>& meta = {});
  void Close() { file_ = h5::File(); }

 private:
  h5::File file_;
};

class FeatureCacheWriter {
 public:
  explicit FeatureCacheWriter(const fs::path& path);
  // patch_major: [h*w, D] (transposed to [1, D, h, w] on write, h5py chunks=True).
  void Add(const std::string& image, int h, int w, int dim, const float* patch_major);
  void Close() { file_ = h5::File(); }

 private:
  h5::File file_;
};

// SAM's record fields derived from a mask (area, XYWH bbox with SAM's inclusive-max convention, a point
// inside the mask, crop box = whole image), for writers that have only masks.
MaskMeta DeriveMaskMeta(const uint8_t* mask, int h, int w);

}  // namespace vpr
