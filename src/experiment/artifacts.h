// Artefacts of a run, kept in a work folder keyed by the configuration prefix that determines them, so that a
// killed run resumes without recomputing finished work: descriptors are written in parts (whole images each)
// through atomic renames, and a part is trusted only if it is complete.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "util/fs.h"

namespace vpr {

// Descriptors of one split: rows of `dim` floats, image i owns rows [offsets[i], offsets[i+1]).
struct SplitDescriptors {
  int dim = 0;
  std::vector<float> data;
  std::vector<int64_t> offsets{0};
  int64_t images() const { return static_cast<int64_t>(offsets.size()) - 1; }
  int64_t segments() const { return offsets.back(); }
  void Append(const float* rows, int64_t n);  // one image with n rows
  std::vector<int64_t> ImageOfSegment() const;
};

// Writes `prefix-NNNNN.bin` parts of whole images into `dir`. The caller decides where parts may end
// (FlushIfFull at its group boundaries), so that a resumed run restarts at a boundary and groups the same
// images as a fresh run.
class DescriptorPartWriter {
 public:
  DescriptorPartWriter(fs::path dir, std::string prefix, int dim, int64_t first_image, int64_t part_bytes);
  void Add(const float* rows, int64_t n);  // one image with n rows
  bool Full() const;                       // the pending images hold >= part_bytes
  void FlushIfFull();                      // writes a part when Full()
  void Flush();                            // writes the pending images (if any) as one part
 private:
  fs::path dir_;
  std::string prefix_;
  int dim_;
  int64_t next_image_, part_bytes_;
  SplitDescriptors pending_;
};

// Loads the complete parts of `prefix` in `dir` covering images [0, k) for the largest such k <= max_images
// and returns k; a part with a bad header or size is reported and ignored (recomputed).
int64_t LoadDescriptorParts(const fs::path& dir, const std::string& prefix, int dim, int64_t max_images,
                            SplitDescriptors* out);
// The same from image `first`: appends the chain of complete parts starting there while it is below `stop`
// (parts lie in [0, max_images)); returns the image after the last part appended (`first` if none).
int64_t LoadDescriptorPartsFrom(const fs::path& dir, const std::string& prefix, int dim, int64_t first, int64_t stop,
                                int64_t max_images, SplitDescriptors* out);
// The smallest image s > `after` at which a part file of `prefix` starts, or `limit` if none is below it: where a
// gap in the parts ends (parts written by the pieces of a sharded run start at their image ranges).
int64_t NextPartStart(const fs::path& dir, const std::string& prefix, int64_t after, int64_t limit);
// Whether complete parts cover images [begin, end): headers and file sizes are checked, the rows are not read.
bool DescriptorPartsCover(const fs::path& dir, const std::string& prefix, int64_t begin, int64_t end,
                          int64_t max_images);

// Small binary blobs (search results) with a header naming what they are.
void SaveMatches(const fs::path& path, int64_t rows, int k, const std::vector<int64_t>& labels,
                 const std::vector<float>& distances);
bool LoadMatches(const fs::path& path, int64_t rows, int k, std::vector<int64_t>* labels, std::vector<float>* distances);

}  // namespace vpr
