#include "io/inspect.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "io/caches.h"
#include "io/hdf5.h"
#include "io/npy.h"
#include "io/pickle.h"
#include "io/sklearn_pca.h"
#include "io/torch_pt.h"
#include "util/error.h"
#include "util/natsort.h"
#include "util/strings.h"

namespace vpr {
namespace {

std::string InspectMasks(const h5::File& f, const std::vector<std::string>& images, const InspectOptions& o) {
  const MaskCache cache(f.path());
  size_t min_s = std::numeric_limits<size_t>::max(), max_s = 0, total = 0, zero = 0;
  std::string noncontiguous;
  int h = -1, w = -1;
  std::string dtype;
  for (size_t i = 0; i < images.size(); ++i) {
    const std::string g = images[i] + "/masks";
    std::vector<std::string> keys = f.Exists(g) ? f.List(g) : std::vector<std::string>();
    NaturalSort(keys);
    min_s = std::min(min_s, keys.size());
    max_s = std::max(max_s, keys.size());
    total += keys.size();
    zero += keys.empty();
    // SAM writes keys 0..S-1; other keys are read in natural order too, but worth a note.
    for (size_t k = 0; k < keys.size(); ++k)
      if (keys[k] != std::to_string(k)) {
        if (noncontiguous.empty()) noncontiguous = images[i];
        break;
      }
    if (!keys.empty()) {
      const h5::DatasetInfo info = f.Info(g + "/0/segmentation");
      if (info.dims.size() != 2)
        ThrowInput("'{}': mask '{}/0/segmentation' has shape {}, expected [H, W]", f.path().string(), g, info.Describe());
      if (h < 0) {
        h = static_cast<int>(info.dims[0]);
        w = static_cast<int>(info.dims[1]);
        dtype = info.Describe();
      } else if (info.dims[0] != h || info.dims[1] != w) {
        ThrowInput("'{}': masks of image '{}' are {}x{} but earlier images have {}x{}", f.path().string(), images[i],
                   info.dims[0], info.dims[1], h, w);
      }
    }
    if (o.full || static_cast<int>(i) < o.sample_images) {
      const ImageMasks m = cache.Read(images[i], false, h > 0 ? h : 0, w > 0 ? w : 0);
      for (size_t s = 0; s < m.count(); ++s)
        if (std::none_of(m.mask(s), m.mask(s) + static_cast<size_t>(m.height) * m.width, [](uint8_t b) { return b; }))
          ThrowInput("'{}': mask {} of image '{}' is empty (SAM never writes empty masks)", f.path().string(), s,
                     images[i]);
    }
  }
  std::ostringstream out;
  out << "SAM masks cache (SPEC 1.1)\n";
  out << fmt::format("  images:          {}\n", images.size());
  out << fmt::format("  masks:           {} in total; per image min {} / mean {:.1f} / max {}\n", total,
                     images.empty() ? 0 : min_s, images.empty() ? 0.0 : double(total) / images.size(), max_s);
  if (zero) out << fmt::format("  images without masks: {}\n", zero);
  if (!noncontiguous.empty())
    out << fmt::format("  note: mask keys are not 0..S-1 (first: image '{}'); they are used in natural order\n",
                       noncontiguous);
  if (h > 0) out << fmt::format("  mask size:       {}x{} (HxW), {}\n", h, w, dtype);
  out << fmt::format("  values checked:  {} images\n", o.full ? images.size() : std::min<size_t>(images.size(), o.sample_images));
  return out.str();
}

std::string InspectFeatures(const h5::File& f, const std::vector<std::string>& images, const InspectOptions& o) {
  const FeatureCache cache(f.path());
  std::array<int64_t, 3> shape{-1, -1, -1};
  std::string dtype;
  double nmin = std::numeric_limits<double>::infinity(), nmax = 0;
  size_t checked = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    const auto s = cache.Shape(images[i]);
    if (shape[0] < 0) {
      shape = s;
      dtype = f.Info(images[i] + "/ift_dino").Describe();
    } else if (s != shape) {
      ThrowInput("'{}': features of image '{}' are [1, {}, {}, {}] but earlier images have [1, {}, {}, {}]",
                 f.path().string(), images[i], s[0], s[1], s[2], shape[0], shape[1], shape[2]);
    }
    if (o.full || static_cast<int>(i) < o.sample_images) {
      const FeatureGrid g = cache.Read(images[i]);  // throws on NaN/Inf
      for (int p = 0; p < g.h * g.w; ++p) {
        double n = 0;
        for (int d = 0; d < g.dim; ++d) n += double(g.patch(p)[d]) * g.patch(p)[d];
        n = std::sqrt(n);
        nmin = std::min(nmin, n);
        nmax = std::max(nmax, n);
      }
      ++checked;
    }
  }
  std::ostringstream out;
  out << "DINO features cache (SPEC 1.2)\n";
  out << fmt::format("  images:          {}\n", images.size());
  if (shape[0] > 0) {
    out << fmt::format("  shape:           [1, D={}, h={}, w={}] ({} patches), {}\n", shape[0], shape[1], shape[2],
                       shape[1] * shape[2], dtype);
    out << fmt::format("  image size:      about {}x{} (w*14 x h*14)\n", shape[2] * 14, shape[1] * 14);
    const char* backbone = shape[0] == 1536 ? "DINOv2 ViT-G/14 (pre-trained)"
                           : shape[0] == 768 ? "DINOv2 ViT-B/14 (fine-tuned, _dinoNV_)"
                                             : "unknown backbone";
    out << fmt::format("  backbone:        {}\n", backbone);
  }
  if (checked) {
    const bool normalised = std::abs(nmin - 1) < 1e-3 && std::abs(nmax - 1) < 1e-3;
    out << fmt::format("  patch norms:     min {:.4f} / max {:.4f} over {} images: {}\n", nmin, nmax, checked,
                       normalised ? "L2-normalised" : "not normalised (the pipeline normalises on load)");
  }
  return out.str();
}

std::string InspectH5(const fs::path& path, const InspectOptions& o) {
  const h5::File f = h5::File::OpenRead(path);
  std::vector<std::string> top = f.List("/");
  NaturalSort(top);
  if (top.empty()) return fmt::format("{}: empty HDF5 file\n", path.string());
  // The first images may have no masks (SAM found nothing): look for the first one that says what this is.
  for (size_t i = 0; i < std::min<size_t>(top.size(), 100); ++i) {
    if (f.IsGroup(top[i] + "/masks")) return InspectMasks(f, top, o);
    if (f.IsDataset(top[i] + "/ift_dino")) return InspectFeatures(f, top, o);
  }
  std::ostringstream out;
  out << fmt::format("HDF5 file with {} top-level objects (not a SegVLAD masks or features cache)\n", top.size());
  for (size_t i = 0; i < std::min<size_t>(top.size(), 10); ++i) out << "  " << top[i] << "\n";
  return out.str();
}

std::string InspectTorch(const fs::path& path) {
  const TorchTensor t = LoadTorchTensor(path);
  std::ostringstream out;
  out << fmt::format("torch tensor: shape [{}], {}\n", fmt::join(t.shape, ", "), t.dtype);
  for (float v : t.data)
    if (!std::isfinite(v)) ThrowInput("'{}': the tensor contains {}", path.string(), v);
  if (t.shape.size() == 2) {
    const int64_t C = t.shape[0], D = t.shape[1];
    double lo = std::numeric_limits<double>::infinity(), hi = 0;
    for (int64_t c = 0; c < C; ++c) {
      double n = 0;
      for (int64_t d = 0; d < D; ++d) n += double(t.data[c * D + d]) * t.data[c * D + d];
      lo = std::min(lo, std::sqrt(n));
      hi = std::max(hi, std::sqrt(n));
    }
    out << fmt::format("  VLAD vocabulary: C={} clusters, D={}; centre norms {:.3f}..{:.3f}\n", C, D, lo, hi);
  }
  return out.str();
}

std::string InspectPickle(const fs::path& path) {
  const py::ValuePtr v = py::LoadPickle(path);
  std::ostringstream out;
  if (v->kind == py::Kind::kObject) {
    out << fmt::format("pickled object {}.{}\n", v->object.module, v->object.name);
    if (v->object.name == "PCA") {
      const SklearnPca p = LoadSklearnPca(path);
      out << fmt::format("  sklearn PCA: {} components x {} features, whiten={}, fitted on {} samples ({}), dtype {}\n",
                         p.n_components, p.n_features, p.whiten, p.n_samples, p.svd_solver, p.dtype);
    }
    return out.str();
  }
  out << fmt::format("pickle: {}\n", py::KindName(v->kind));
  if (v->kind == py::Kind::kDict) {
    for (const auto& [k, val] : v->dict)
      out << fmt::format("  {}: {}\n", k->kind == py::Kind::kStr ? k->s : py::KindName(k->kind), py::KindName(val->kind));
  } else if (v->kind == py::Kind::kList || v->kind == py::Kind::kTuple) {
    out << fmt::format("  {} items\n", v->items.size());
  }
  return out.str();
}

std::string InspectNpy(const fs::path& path) {
  const py::NdArray a = LoadNpy(path);
  return fmt::format("numpy array: dtype {}, shape [{}]{}\n", a.dtype, fmt::join(a.shape, ", "),
                     a.fortran_order ? ", Fortran order" : "");
}

}  // namespace

std::string InspectFile(const fs::path& path, const InspectOptions& o) {
  std::error_code ec;
  if (!fs::exists(path, ec)) ThrowInput("file not found: '{}'", path.string());
  const std::string ext = ToLower(path.extension().string());
  std::string body;
  if (ext == ".h5" || ext == ".hdf5") {
    body = InspectH5(path, o);
  } else if (ext == ".pt" || ext == ".pth") {
    body = InspectTorch(path);
  } else if (ext == ".pkl" || ext == ".pickle") {
    body = InspectPickle(path);
  } else if (ext == ".npy") {
    body = InspectNpy(path);
  } else {
    // Unknown extension: try HDF5 by signature.
    body = InspectH5(path, o);
  }
  return fmt::format("{} ({})\n{}", path.string(), FormatBytes(static_cast<double>(fs::file_size(path, ec))), body);
}

}  // namespace vpr
