#include "io/global_descriptors.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "io/hdf5.h"
#include "util/error.h"

namespace vpr {
namespace {

void CheckSplit(const std::string& split) {
  if (split != "db" && split != "q") Throw("global descriptors: split '{}' is neither db nor q", split);
}

}  // namespace

std::string ReadGlobalDescriptorsMethod(const fs::path& file) {
  const h5::File f = h5::File::OpenRead(file);
  return f.HasAttribute("/", "method") ? f.ReadStringAttribute("/", "method") : "";
}

GlobalDescriptors ReadGlobalDescriptors(const fs::path& file, const std::string& split) {
  CheckSplit(split);
  const h5::File f = h5::File::OpenRead(file);
  if (!f.HasAttribute("/", "format"))
    ThrowInput("'{}' has no root attribute 'format': expected a {} file of precomputed global descriptors",
               file.string(), kGlobalDescriptorsFormat);
  const std::string format = f.ReadStringAttribute("/", "format");
  if (format != kGlobalDescriptorsFormat)
    ThrowInput("'{}' has format '{}', expected '{}'", file.string(), format, kGlobalDescriptorsFormat);
  const std::string dpath = "/" + split + "/descriptors", npath = "/" + split + "/names";
  for (const auto& p : {dpath, npath})
    if (!f.IsDataset(p)) ThrowInput("'{}' has no dataset {} ({} format)", file.string(), p, kGlobalDescriptorsFormat);
  const h5::DatasetInfo info = f.Info(dpath);
  if (info.dims.size() != 2 || info.type_class != h5::TypeClass::kFloat)
    ThrowInput("'{}' {} is {}, expected float32 [N, d]", file.string(), dpath, info.Describe());
  GlobalDescriptors d;
  d.names = f.ReadStrings(npath);
  d.dim = static_cast<int>(info.dims[1]);
  if (static_cast<int64_t>(d.names.size()) != info.dims[0])
    ThrowInput("'{}': {} has {} names but {} has {} rows", file.string(), npath, d.names.size(), dpath, info.dims[0]);
  if (d.dim < 1) ThrowInput("'{}' {} has d = 0", file.string(), dpath);
  d.data = f.ReadFloats(dpath);
  for (size_t i = 0; i < d.data.size(); ++i)
    if (!std::isfinite(d.data[i]))
      ThrowInput("'{}' {}: row {} ('{}') has a non-finite value at column {}", file.string(), dpath, i / d.dim,
                 d.names[i / d.dim], i % d.dim);
  return d;
}

GlobalDescriptorFile ReadGlobalDescriptorFile(const fs::path& file) {
  GlobalDescriptorFile g;
  g.method = ReadGlobalDescriptorsMethod(file);
  g.db = ReadGlobalDescriptors(file, "db");
  g.q = ReadGlobalDescriptors(file, "q");
  if (g.db.dim != g.q.dim)
    ThrowInput("'{}': database descriptors have d = {} but query descriptors d = {}", file.string(), g.db.dim, g.q.dim);
  return g;
}

void WriteGlobalDescriptorFile(const fs::path& file, const GlobalDescriptorFile& g) {
  h5::File f = h5::File::Create(file);
  f.WriteStringAttribute("/", "format", kGlobalDescriptorsFormat);
  if (!g.method.empty()) f.WriteStringAttribute("/", "method", g.method);
  for (const auto& [split, d] : {std::pair<const char*, const GlobalDescriptors*>{"db", &g.db}, {"q", &g.q}}) {
    VPR_CHECK(d->data.size() == d->names.size() * static_cast<size_t>(d->dim), "{}: {} values for {} names x d = {}",
              split, d->data.size(), d->names.size(), d->dim);
    f.CreateGroup(std::string("/") + split);
    f.WriteFloats(std::string("/") + split + "/descriptors", {d->count(), d->dim}, d->data.data());
    f.WriteStrings(std::string("/") + split + "/names", d->names);
  }
}

GlobalDescriptors MatchToImageOrder(const GlobalDescriptors& d, const std::vector<std::string>& dataset_names,
                                    const fs::path& file, const std::string& split) {
  std::unordered_map<std::string, int64_t> row_of;
  for (int64_t i = 0; i < d.count(); ++i)
    if (!row_of.emplace(d.names[i], i).second)
      ThrowInput("'{}' split {}: image '{}' is listed twice (rows {} and {})", file.string(), split, d.names[i],
                 row_of[d.names[i]], i);
  GlobalDescriptors out;
  out.dim = d.dim;
  out.names = dataset_names;
  out.data.resize(dataset_names.size() * static_cast<size_t>(d.dim));
  std::vector<uint8_t> used(d.names.size(), 0);
  for (size_t i = 0; i < dataset_names.size(); ++i) {
    const auto it = row_of.find(dataset_names[i]);
    if (it == row_of.end())
      ThrowInput("'{}' split {}: no descriptor for the dataset's image {} '{}' (the file has {} images{})", file.string(),
                 split, i, dataset_names[i], d.count(),
                 d.count() > 0 ? fmt::format(", its first is '{}'", d.names[0]) : std::string());
    used[it->second] = 1;
    std::copy_n(d.row(it->second), d.dim, out.data.begin() + static_cast<int64_t>(i) * d.dim);
  }
  for (int64_t i = 0; i < d.count(); ++i)
    if (!used[i])
      ThrowInput("'{}' split {}: image '{}' (row {}) is not an image of the dataset ({} images)", file.string(), split,
                 d.names[i], i, dataset_names.size());
  return out;
}

}  // namespace vpr
