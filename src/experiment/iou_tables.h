// The database's IoU tables (segments/iou_filter.h) as artefacts beside its descriptor parts, so that an IoU psi
// sweep describes the database once: descriptors are stored unfiltered and each cell selects its kept rows
// before building the index. The tables of the images of descriptor part `db-NNNNNNNNN.bin` are the extra part
// `db-extra-NNNNNNNNN.bin` (same first image, same images), written just before that descriptor part: a run
// killed between the two leaves a table part without its descriptors (recomputed and overwritten), never
// descriptors without their tables.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "experiment/artifacts.h"
#include "segments/iou_filter.h"
#include "util/fs.h"

namespace vpr {

// The extra part name of `prefix` starting at `first_image`.
std::string IouTablePartName(const std::string& prefix, int64_t first_image);

// Writes the tables of images [first_image, first_image + tables.size()) as one part (atomic rename).
void SaveIouTablePart(const fs::path& dir, const std::string& prefix, int64_t first_image,
                      const std::vector<IouTable>& tables);

// Appends the tables of the chain of complete extra parts starting at image `first` while below `stop` (parts
// lie in [0, max_images)); returns the image after the last part appended (`first` if none). A damaged part
// (size, header or checksum) is reported and ends the chain.
int64_t LoadIouTablesFrom(const fs::path& dir, const std::string& prefix, int64_t first, int64_t stop,
                          int64_t max_images, std::vector<IouTable>* out);

// Database rows kept by the IoU filter at psi: per image IouFilterKept(tables[i], psi), in image order.
// InputError when a table does not match its image's descriptor rows.
SplitDescriptors SelectIouKept(const SplitDescriptors& db, const std::vector<IouTable>& tables, double psi);

// Keeps the first `images` images of `d` (drops the rest).
void TruncateImages(SplitDescriptors* d, int64_t images);

}  // namespace vpr
