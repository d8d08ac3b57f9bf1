// Tiny synthetic datasets written in each real dataset's published layout (folders of empty image files
// with the right names, ground-truth files in the real formats), for the adapter tests and for end-to-end
// runs: write a layout under a data root, then LoadDataset(layout.dataset, {data_root, ..., the project's
// datasets/ folder}) and compare with layout.db_images / q_images / positives. Cache files are not written
// (the synth module writes them at the descriptor's cache paths).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "util/fs.h"

namespace vpr::test {

struct Pos {
  double x = 0, y = 0, z = 0;
};

struct Layout {
  fs::path data_root;
  std::string dataset;  // descriptor name in datasets/
  fs::path root;        // data_root / the descriptor's root
  std::vector<std::string> db_images, q_images;  // expected cache keys, natural order
  std::vector<std::vector<int64_t>> positives;   // expected positives (computed by brute force / by hand)
  std::vector<std::vector<int64_t>> junk;        // revisitop only
};

// Empty files dir/name for every name.
void TouchImages(const fs::path& dir, const std::vector<std::string>& names);
// O(nq * ndb) reference for radius rules (inclusive, squared distances), independent of the grid search.
std::vector<std::vector<int64_t>> BrutePositives(const std::vector<Pos>& db, const std::vector<Pos>& q, double radius,
                                                 int dims);
// A VG-style name "@east@north@zone@T@@@@@@@@@@@@@@stem.jpg" (fields 1 and 2 are the UTM).
std::string VgName(double east, double north, const std::string& stem);

// Baidu Mall: training_images_undistort/, query_images_undistort/, training_gt/, query_gt/ (.camera files
// with the given centres; rotations from `db_euler` / `q_euler` (zyx degrees) when given, else identity).
Layout WriteBaidu(const fs::path& data_root, const std::vector<Pos>& db, const std::vector<Pos>& q,
                  const std::vector<Pos>& db_euler = {}, const std::vector<Pos>& q_euler = {});
// AmsterTime: new/ and old/ with n pairs sharing their stem.
Layout WriteAmsterTime(const fs::path& data_root, size_t n);
// Pitts30K: VG-named images (UTM = x, y) in pitts30k/images/test/{database,queries}, and, when `mat`,
// pitts30k_test.mat (dbStruct) naming the same images.
Layout WritePitts30k(const fs::path& data_root, const std::vector<Pos>& db, const std::vector<Pos>& q, bool mat = true);
// SF-XL: VG-named images in SFXL/{database,queries}.
Layout WriteSfxl(const fs::path& data_root, const std::vector<Pos>& db, const std::vector<Pos>& q);
// MSLS val: ${data_root}/msls_npy_files/msls_val_*.npy for both cities (`other` images of the other city
// are mixed in, one cross-city positive and one query outside qIdx included), and msls{CPH,SF}/{database,
// query} folders. Keys are chosen so that the natural order is the reverse of the file order, which
// exercises the re-indexing. Positives: radius 25 m on the positions (within the city).
Layout WriteMsls(const fs::path& data_root, const std::string& city, const std::vector<Pos>& db,
                 const std::vector<Pos>& q);
// The official MSLS CSV layout for the same data: msls{CPH,SF}/train_val/{city}/{database,query}/
// postprocessed.csv with key, easting, northing (and the image folders).
Layout WriteMslsCsv(const fs::path& data_root, const std::string& city, const std::vector<Pos>& db,
                    const std::vector<Pos>& q);
// 17Places: ref/ and query/ with n frames each; positives i-window..i+window; when `vprbench` also
// ground_truth_new.npy ([q, refs] rows) holding the same positives.
Layout Write17Places(const fs::path& data_root, size_t n, int64_t window = 15, bool vprbench = false);
// VPAir: reference_views/, queries/, distractors/ (2 files), vpair_gt.npy with positives |i - j| <= 1.
Layout WriteVpair(const fs::path& data_root, size_t n);
// InsideOut: ref_images/, query_images/, gps_db_correct.pkl (numpy [n, 2]) and gps_q_new.pkl (list of
// tuples), positives within 50 m.
Layout WriteInsideOut(const fs::path& data_root, const std::vector<Pos>& db, const std::vector<Pos>& q);
// ROxford5k / RParis6k ("roxford5k" | "rparis6k"): jpg/ and gnd_NAME.pkl (`mat`: also gnd_NAME.mat, 1-based).
// Query j: easy {j % ndb}, hard {(j + 1) % ndb}, junk {(j + 2) % ndb}; expected = Medium protocol.
Layout WriteRevisitop(const fs::path& data_root, const std::string& name, size_t ndb, size_t nq, bool mat = false);
// Baidu OOI: baidu/query_images_undistort (database), baidu/training_images_undistort (object images),
// baidu/ooi_annotations.json: object j is a box in image j % nimages with positives {j % ndb}.
Layout WriteBaiduOoi(const fs::path& data_root, size_t ndb, size_t nobjects);

// Any of the above by descriptor name with ndb database and nq query images placed so that query j's only
// positive is database j (for j < ndb) under the dataset's rule.
Layout WriteLayout(const std::string& dataset, const fs::path& data_root, size_t ndb, size_t nq);
std::vector<std::string> LayoutDatasets();  // names WriteLayout accepts

}  // namespace vpr::test
