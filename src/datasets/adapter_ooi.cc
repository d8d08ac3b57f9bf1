// Baidu OOI (SPEC 2.1 / section 3): the database is the descriptor's db_images (the Baidu query images),
// the queries are the annotated objects, one per object, in file order (ooi.h defines the format).
#include <algorithm>

#include "datasets/adapter.h"
#include "datasets/image_lists.h"
#include "datasets/ooi.h"
#include "datasets/positives.h"
#include "util/error.h"
#include "util/log.h"

namespace vpr {
namespace {

void OoiAdapter(const AdapterContext& c, Options& o, Dataset& ds) {
  const fs::path file = o.Path("annotations", "ooi_annotations.json");
  o.Finish();
  RequireImages(ds, c, true, false);
  const std::string w = "dataset " + c.dataset + " (" + file.string() + ")";
  const auto anns = ReadOoiAnnotations(file, ds.image_width, ds.image_height, ds.sam_width, ds.sam_height);
  const NameIndex db(ds.db_images);
  ds.gt = GroundTruth();
  ds.objects.clear();
  std::vector<std::string> q_images;
  for (const auto& a : anns) {
    OoiObject obj;
    obj.id = a.id;
    obj.image = ImageKey(a.image);
    obj.shape = a.shape;
    obj.width = ds.sam_width;
    obj.height = ds.sam_height;
    if (a.shape == "box") {
      obj.mask = RasteriseBox(a.box, a.ann_width, a.ann_height, obj.width, obj.height);
    } else if (a.shape == "polygon") {
      obj.mask = RasterisePolygon(a.polygon, a.ann_width, a.ann_height, obj.width, obj.height);
    } else {
      int mw = 0, mh = 0;
      const auto m = ReadMaskFile(a.mask_file, &mw, &mh);
      obj.mask = ResampleMask(m, mw, mh, obj.width, obj.height);
    }
    if (obj.area() == 0)
      ThrowInput("{}: object '{}' covers no pixel at the SAM resolution {}x{}", w, a.id, obj.width, obj.height);
    std::vector<int64_t> pos;
    for (const auto& r : a.positives) {
      int64_t i = r.is_name ? db.Find(r.name) : r.index;
      if (i < 0 || i >= static_cast<int64_t>(ds.db_images.size()))
        ThrowInput("{}: object '{}' lists positive {}, not a database image ({} images)", w, a.id,
                   r.is_name ? "'" + r.name + "'" : std::to_string(r.index), ds.db_images.size());
      pos.push_back(i);
    }
    std::sort(pos.begin(), pos.end());
    pos.erase(std::unique(pos.begin(), pos.end()), pos.end());
    ds.gt.positives.push_back(std::move(pos));
    q_images.push_back(obj.image);
    ds.objects.push_back(std::move(obj));
  }
  ds.q_images = std::move(q_images);  // one entry per object (an image may repeat)
  ds.gt.junk.assign(ds.q_images.size(), {});
  ds.gt.rule = "ooi-annotations";
  ds.gt.source = file.string();
  ds.gt.notes = "one query per annotated object; q_images may repeat";
  // Objects without positives stay queries (a miss, or skipped by eval.queries_without_positives): reported,
  // never dropped silently.
  const std::vector<std::string> lonely = ObjectsWithoutPositives(ds);
  if (!lonely.empty()) {
    const std::string names = fmt::format("{}", fmt::join(lonely, ", "));
    ds.gt.notes += fmt::format("; {} objects without positives: {}", lonely.size(), names);
    LogWarn("{}: {} of {} objects have no positives: {}", w, lonely.size(), ds.objects.size(), names);
  }
}

}  // namespace

std::vector<std::string> ObjectsWithoutPositives(const Dataset& ds) {
  std::vector<std::string> out;
  for (size_t i = 0; i < ds.objects.size() && i < ds.gt.positives.size(); ++i)
    if (ds.gt.positives[i].empty()) out.push_back(ds.objects[i].id);
  return out;
}

void RegisterOoiAdapter(std::vector<AdapterInfo>& r) {
  r.push_back({"ooi",
               "object-of-interest queries (vprbench-ooi/1 JSON/YAML `annotations`): one query per object, mask "
               "rasterised at the SAM size, positives = database names or indices",
               OoiAdapter});
}

}  // namespace vpr
