#include "segments/object.h"

#include <algorithm>

#include "util/error.h"

namespace vpr {

ImageMasks AppendObjectSegment(const ImageMasks& masks, const std::vector<uint8_t>& object_mask, int object_w,
                               int object_h, const std::string& object_id, int* virtual_index) {
  if (object_mask.size() != static_cast<size_t>(object_w) * object_h)
    ThrowInput("object '{}' of image '{}': mask buffer has {} values, expected {}x{}", object_id, masks.image,
               object_mask.size(), object_w, object_h);
  if (masks.count() > 0 && (masks.width != object_w || masks.height != object_h))
    ThrowInput("object '{}' of image '{}' is {}x{} (WxH), but the image's SAM masks are {}x{}", object_id,
               masks.image, object_w, object_h, masks.width, masks.height);
  if (std::none_of(object_mask.begin(), object_mask.end(), [](uint8_t v) { return v != 0; }))
    ThrowInput("object '{}' of image '{}' covers no pixel at {}x{}", object_id, masks.image, object_w, object_h);
  ImageMasks out = masks;
  out.width = object_w;
  out.height = object_h;
  out.keys.push_back("ooi:" + object_id);
  for (uint8_t v : object_mask) out.bits.push_back(v ? 1 : 0);
  if (!out.meta.empty()) out.meta.push_back(DeriveMaskMeta(object_mask.data(), object_h, object_w));
  if (virtual_index) *virtual_index = static_cast<int>(out.count()) - 1;
  return out;
}

}  // namespace vpr
