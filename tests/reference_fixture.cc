#include "reference_fixture.h"

#include "test_support.h"

namespace vpr::test {

const ReferenceFixture& ReferenceFixture::Get() {
  static const ReferenceFixture* f = [] {
    auto* r = new ReferenceFixture();
    r->dir = SegvladDevDir();
    r->inputs = r->dir / "inputs";
    const fs::path out = r->inputs / "synthdev" / "out";
    r->db_masks = out / "synthdev_r_masks_112.h5";
    r->q_masks = out / "synthdev_q_masks_112.h5";
    r->db_features = out / "synthdev_r_dino_224.h5";
    r->q_features = out / "synthdev_q_dino_224.h5";
    r->vocabulary = r->inputs / "cache/vocabulary/dinov2_vitg14/l31_value_c32/synthdev/c_centers.pt";
    r->out = h5::File::OpenRead(r->dir / "reference_outputs.h5");
    r->db_names = r->out.ReadStrings("inputs/db_names");
    r->q_names = r->out.ReadStrings("inputs/q_names");
    const auto ind = r->out.ReadInt64s("inputs/gt_indices");
    const auto ptr = r->out.ReadInt64s("inputs/gt_indptr");
    for (size_t q = 0; q + 1 < ptr.size(); ++q) r->positives.emplace_back(ind.begin() + ptr[q], ind.begin() + ptr[q + 1]);
    r->db_offsets = r->out.ReadInt64s("segments/db_offsets");
    r->q_offsets = r->out.ReadInt64s("segments/q_offsets");
    r->db_image = r->out.ReadInt64s("segments/db_image");
    r->q_image = r->out.ReadInt64s("segments/q_image");
    // q_offsets is stored without the total for some fixtures; make it [n + 1].
    if (r->q_offsets.size() == r->q_names.size()) r->q_offsets.push_back(static_cast<int64_t>(r->q_image.size()));
    if (r->db_offsets.size() == r->db_names.size()) r->db_offsets.push_back(static_cast<int64_t>(r->db_image.size()));
    return r;
  }();
  return *f;
}

SklearnPca ReferenceFixture::Pca(int order) const {
  const std::string g = "pca/o" + std::to_string(order) + "/";
  SklearnPca p;
  p.mean = out.ReadFloats(g + "mean_");
  p.components = out.ReadFloats(g + "components_");
  p.explained_variance = out.ReadFloats(g + "explained_variance_");
  p.explained_variance_ratio = out.ReadFloats(g + "explained_variance_ratio_");
  p.singular_values = out.ReadFloats(g + "singular_values_");
  p.n_components = static_cast<int64_t>(p.explained_variance.size());
  p.n_features = static_cast<int64_t>(p.mean.size());
  p.n_samples = 533;
  p.whiten = true;
  return p;
}

}  // namespace vpr::test
