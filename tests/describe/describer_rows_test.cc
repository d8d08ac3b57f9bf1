// ImageDescriber::DescribeRawRows (the PCA training sample, SPEC 1.4) against DescribeRaw on the reference
// fixture's database images: for every aggregation and orders 0 and 3, the rows it returns are DescribeRaw's
// rows picked afterwards, bit for bit, whether it aggregated only the picked SuperSegments (hard VLAD, SAP,
// GAP) or all of them.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "describe/describer.h"
#include "describe/pca_sample.h"
#include "reference_fixture.h"
#include "test_support.h"

namespace vpr {
namespace {

struct Case {
  Aggregation method;
  bool nearest_grid;
  bool selectable;  // aggregates the picked SuperSegments only
};

// Rows `rows` of DescribeRaw's [S, dim] output.
std::vector<double> PickRows(const ImageDescription& all, int dim, const std::vector<int>& rows) {
  std::vector<double> out;
  for (int s : rows) out.insert(out.end(), all.raw.begin() + s * dim, all.raw.begin() + (s + 1) * dim);
  return out;
}

class DescribeRawRows : public ::testing::TestWithParam<Case> {};

TEST_P(DescribeRawRows, EqualTheRowsPickedFromDescribeRawBitForBit) {
  const auto& fx = test::ReferenceFixture::Get();
  const Vocabulary vocab = Vocabulary::Load(fx.vocabulary);
  const GridMapping grid(fx.image_w, fx.image_h, fx.sam_w, fx.sam_h);
  const MaskCache masks(fx.db_masks);
  const FeatureCache features(fx.db_features);
  for (int order : {0, 3}) {
    DescribeOptions o;
    o.regions.order = order;
    o.aggregation.method = GetParam().method;
    o.aggregation.nearest_grid = GetParam().nearest_grid;
    const ImageDescriber d(o, grid, &vocab, nullptr, fx.dim);
    EXPECT_EQ(MakeAggregator(o.aggregation, &vocab, fx.dim)->selectable_rows(), GetParam().selectable);
    const int dim = d.raw_dim();
    for (size_t i = 0; i < fx.db_names.size(); ++i) {
      SCOPED_TRACE(fmt::format("order {}, image {}", order, i));
      const ImageMasks m = masks.Read(fx.db_names[i], false, fx.sam_h, fx.sam_w);
      const FeatureGrid f = features.Read(fx.db_names[i], fx.grid_h, fx.grid_w, fx.dim);
      const RegionInput in = MasksInput(m, static_cast<int64_t>(i));
      const ImageDescription all = d.DescribeRaw(in, f, false);
      // The PCA sample at two ratios, and every row in reverse order.
      std::vector<int> reversed(all.num_segments);
      std::iota(reversed.rbegin(), reversed.rend(), 0);
      for (const std::vector<int>& rows : {PcaSampleRows(all.num_segments, 0.3, 7, i),
                                           PcaSampleRows(all.num_segments, 0.06, 7, i), reversed}) {
        int seen = -1;
        const ImageDescription some = d.DescribeRawRows(in, f, [&](int S) {
          seen = S;
          return rows;
        });
        EXPECT_EQ(seen, all.num_segments) << "the chooser sees S after the kept-rows filter";
        ASSERT_EQ(some.num_segments, static_cast<int>(rows.size()));
        EXPECT_EQ(some.raw, PickRows(all, dim, rows));
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Aggregations, DescribeRawRows,
                         ::testing::Values(Case{Aggregation::kVladHard, false, true},
                                           Case{Aggregation::kVladSoft, false, false},
                                           Case{Aggregation::kSap, false, true}, Case{Aggregation::kSap, true, true},
                                           Case{Aggregation::kSapMask, false, false},
                                           Case{Aggregation::kGap, false, true}, Case{Aggregation::kGem, false, false}),
                         [](const auto& info) {
                           std::string name(EnumName(info.param.method));
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name + (info.param.nearest_grid ? "_nearest_grid" : "");
                         });

TEST(DescribeRawRows, RefusesARowOutsideTheImage) {
  const auto& fx = test::ReferenceFixture::Get();
  const Vocabulary vocab = Vocabulary::Load(fx.vocabulary);
  const GridMapping grid(fx.image_w, fx.image_h, fx.sam_w, fx.sam_h);
  const ImageMasks m = MaskCache(fx.db_masks).Read(fx.db_names[0], false, fx.sam_h, fx.sam_w);
  const FeatureGrid f = FeatureCache(fx.db_features).Read(fx.db_names[0], fx.grid_h, fx.grid_w, fx.dim);
  const ImageDescriber d(DescribeOptions{}, grid, &vocab, nullptr, fx.dim);
  EXPECT_THROW_WITH(d.DescribeRawRows(MasksInput(m), f, [](int S) { return std::vector<int>{S}; }), "picked of");
}

TEST(PcaSampleRows, TakesTheTruncatedShareOfAShuffleOrAllInOrder) {
  EXPECT_EQ(PcaSampleRows(5, 1.0, 42, 3), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(PcaSampleRows(86, 50000.0 / 871000.0, 42, 3).size(), 4u) << "int(86 * 0.0574)";
  EXPECT_EQ(PcaSampleRows(17, 0.0574, 42, 3).size(), 0u);
  EXPECT_EQ(PcaSampleRows(40, 0.5, 42, 3), PcaSampleRows(40, 0.5, 42, 3));
  EXPECT_NE(PcaSampleRows(40, 0.5, 42, 3), PcaSampleRows(40, 0.5, 42, 4)) << "seeded per image";
}

}  // namespace
}  // namespace vpr
