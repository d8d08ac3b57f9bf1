// fuzz_make_seeds OUT: writes the seed inputs that tests/data does not hold (small HDF5 caches, a torch.save
// tensor, MAT files as matio writes them, compressed and not, and a run file) into OUT/<target>/. fuzz/run.sh
// adds the files of tests/data, datasets/ and experiments/. Seeds are made at fuzz time, never committed.
#include <matio.h>

#include <cstdio>
#include <string>
#include <vector>

#include "datasets/matfile.h"
#include "io/caches.h"
#include "io/torch_pt.h"
#include "util/error.h"
#include "util/fs.h"

namespace {

using vpr::fs::path;

void Hdf5Seeds(const path& dir) {
  vpr::MaskCacheWriter masks(dir / "masks.h5");
  std::vector<uint8_t> bits(2 * 4 * 6, 0);
  for (int i = 0; i < 6; ++i) bits[i] = 1;           // mask 0: first row
  for (int i = 0; i < 4; ++i) bits[24 + i * 6] = 1;  // mask 1: first column
  masks.Add("img_0.jpg", 4, 6, bits);
  masks.Add("img_1.jpg", 4, 6, std::vector<uint8_t>(bits.begin(), bits.begin() + 24));
  masks.Close();
  vpr::FeatureCacheWriter features(dir / "features.h5");
  std::vector<float> grid(2 * 3 * 4);
  for (size_t i = 0; i < grid.size(); ++i) grid[i] = 0.25f * static_cast<float>(i % 7) - 0.5f;
  features.Add("img_0.jpg", 2, 3, 4, grid.data());
  features.Add("img_1.jpg", 2, 3, 4, grid.data());
  features.Close();
}

void MatSeeds(const path& dir) {
  using vpr::mat::Value;
  const Value db = Value::Struct(1, 1, {"whichSet", "dbImageFns", "utmDb", "numDb"},
                                 {Value::Str("test"), Value::CellColumn({"a.jpg", "b.jpg"}),
                                  Value::Matrix(2, 2, {1.5, 2.5, 3.0, 4.0}), Value::Number(2)});
  vpr::mat::WriteMatFile(dir / "plain.mat", {{"dbStruct", db}});
  // The same kinds of variables written compressed (miCOMPRESSED elements), as MATLAB's default -v7 does.
  mat_t* m = Mat_CreateVer((dir / "compressed.mat").c_str(), nullptr, MAT_FT_MAT5);
  if (!m) vpr::Throw("cannot create {}", (dir / "compressed.mat").string());
  size_t dims[2] = {2, 3};
  double values[6] = {1, 2, 3, 4, 5, 6};
  matvar_t* v = Mat_VarCreate("numbers", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, values, 0);
  Mat_VarWrite(m, v, MAT_COMPRESSION_ZLIB);
  Mat_VarFree(v);
  char text[] = "hello";
  size_t tdims[2] = {1, 5};
  v = Mat_VarCreate("text", MAT_C_CHAR, MAT_T_UINT8, 2, tdims, text, 0);
  Mat_VarWrite(m, v, MAT_COMPRESSION_ZLIB);
  Mat_VarFree(v);
  size_t cdims[2] = {1, 1};
  // One element: a second one written this way did not read back (Mat_VarGetCell gave null; not investigated).
  matvar_t* cells[1] = {Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UINT8, 2, tdims, text, 0)};
  v = Mat_VarCreate("cells", MAT_C_CELL, MAT_T_CELL, 2, cdims, cells, 0);
  Mat_VarWrite(m, v, MAT_COMPRESSION_ZLIB);
  Mat_VarFree(v);
  Mat_Close(m);
}

void RunSeeds(const path& dir) {
  vpr::WriteFileAtomic(dir / "run.yaml",
                       "name: fuzz\ndataset: pitts30k\npipeline:\n  vocabulary: domain\n  regions: {order: 2}\n"
                       "  pca: {components: 32}\n  eval: {recall_at: [1, 5]}\nvariants:\n"
                       "  - label: global\n    regions: {source: global, order: 0}\n    pca: {enabled: false}\n"
                       "  - {label: o1, regions: {order: 1}}\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds OUT\n");
    return 1;
  }
  try {
    const path out = argv[1];
    for (const char* t : {"hdf5", "zip_torch", "mat", "run_yaml"}) vpr::EnsureDir(out / t);
    Hdf5Seeds(out / "hdf5");
    vpr::SaveTorchTensor(out / "zip_torch" / "c_centers.pt", {2, 4}, {1, 0, 0, 0, 0, 1, 0, 0});
    MatSeeds(out / "mat");
    RunSeeds(out / "run_yaml");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_make_seeds: %s\n", e.what());
    return 2;
  }
  return 0;
}
