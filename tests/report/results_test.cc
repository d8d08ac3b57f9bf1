// FromResults / LoadResults on hand-made result JSONs shaped like experiment/pipeline.cc's output.
#include <gtest/gtest.h>

#include "report/paper.h"
#include "report/results.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr::report {
namespace {

fs::path PaperDir() { return fs::path(VPRBENCH_SOURCE_DIR) / "results" / "paper"; }

// A minimal result: the fields the pipeline writes that reports read.
Json MakeResult(const std::string& dataset, int order, const std::string& agg, double r1, double r5, double r10,
                int64_t storage, double ms, const std::string& label = "") {
  Json j;
  j["vprbench_version"] = "0.1.0";
  j["config"] = "dinov2_vitg14|vocab=domain|regions=sam|order=" + std::to_string(order) + "|small=code|agg=" + agg +
                "|pca=1024w:fit:s42:m50000:auto:f32|index=flat:k200|rank=simw:global:50:numpy|top=10|recall=auto:1,5,10";
  j["config_id"] = "0123456789abcdef";
  if (!label.empty()) j["label"] = label;
  j["dataset"] = {{"name", dataset}, {"db_images", 40}, {"query_images", 30}};
  j["options"] = {{"regions", {{"source", "sam"}, {"order", order}}}, {"aggregation", agg}};
  j["recall"] = {{"1", r1}, {"5", r5}, {"10", r10}};
  j["segments"] = {{"database", 500 + order}, {"query", 380}};
  j["descriptor_dim"] = 32;
  j["storage_bytes"] = storage;
  j["time_s"] = {{"search", 0.01}, {"total", 1.25}};
  j["retrieval_ms_per_query"] = ms;
  return j;
}

TEST(FromResults, RowsByLabelDefaultColumns) {
  const std::vector<Json> rs = {MakeResult("synthdev", 3, "vlad-hard", 0.7241, 0.8966, 0.93, 68224, 0.12, "SegVLAD o3"),
                                MakeResult("synthdev", 0, "vlad-hard", 0.5, 0.75, 0.8, 34000, 0.05, "SegVLAD o0")};
  const ResultTable t = FromResults(rs, TableSpec{});
  ASSERT_EQ(t.columns.size(), 3u);  // R@1, R@5, R@10 in the order of the result's recall keys
  EXPECT_EQ(t.columns[0].header, "R@1");
  EXPECT_EQ(t.columns[2].header, "R@10");
  EXPECT_EQ(t.row_header, "Method");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0].label, "SegVLAD o3");
  EXPECT_DOUBLE_EQ(*t.rows[1].cells[1].value, 0.75);
  EXPECT_EQ(ToMarkdown(t),
            "| Method     |  R@1 |  R@5 | R@10 |\n"
            "| :--------- | ---: | ---: | ---: |\n"
            "| SegVLAD o3 | 72.4 | 89.7 | 93.0 |\n"
            "| SegVLAD o0 | 50.0 | 75.0 | 80.0 |\n");
}

TEST(FromResults, GroupedByDatasetWithMissingCells) {
  // rows = order, columns = dataset x {R@1, R@5} (the layout of the paper's tables 2 and 3).
  const std::vector<Json> rs = {MakeResult("baidu", 3, "vlad-hard", 0.777, 0.926, 0.95, 1, 1),
                                MakeResult("amstertime", 3, "vlad-hard", 0.568, 0.777, 0.8, 1, 1),
                                MakeResult("baidu", 0, "vlad-hard", 0.731, 0.899, 0.9, 1, 1)};
  TableSpec spec;
  spec.rows = "options.regions.order";
  spec.column_group = "dataset";
  spec.columns = ColumnSpec::ParseList("R@1,R@5");
  const ResultTable t = FromResults(rs, spec);
  EXPECT_EQ(t.row_header, "order");
  ASSERT_EQ(t.columns.size(), 4u);
  EXPECT_EQ(t.columns[0].group, "baidu");
  EXPECT_EQ(t.columns[2].group, "amstertime");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0].label, "3");
  EXPECT_EQ(t.rows[1].label, "0");
  EXPECT_DOUBLE_EQ(*t.rows[0].cells[2].value, 0.568);
  EXPECT_FALSE(t.rows[1].cells[2].value);  // order 0 was not run on amstertime
  EXPECT_EQ(ToCsv(t), "order,baidu R@1,baidu R@5,amstertime R@1,amstertime R@5\r\n3,77.7,92.6,56.8,77.7\r\n0,73.1,89.9,,\r\n");
  TableSpec sorted = spec;
  sorted.sort_rows = true;
  EXPECT_EQ(FromResults(rs, sorted).rows[0].label, "0");
}

TEST(FromResults, NamedAndPathColumns) {
  const std::vector<Json> rs = {MakeResult("d", 3, "vlad-hard", 0.5, 0.6, 0.7, 3 << 20, 2.5, "a")};
  TableSpec spec;
  spec.columns = ColumnSpec::ParseList(
      "storage, storage:MiB1, time, total_time, db_segments, options.aggregation, dataset.db_images, time_s.search:ms2=Search");
  const ResultTable t = FromResults(rs, spec);
  std::vector<std::string> headers;
  for (const auto& c : t.columns) headers.push_back(c.header);
  EXPECT_EQ(headers, (std::vector<std::string>{"Storage", "Storage (MiB)", "Time (ms)", "Total time (ms)", "N_db",
                                               "options.aggregation", "dataset.db_images", "Search"}));
  EXPECT_EQ(ToCsv(t), "Method,Storage,Storage (MiB),Time (ms),Total time (ms),N_db,options.aggregation,dataset.db_images,Search\r\n"
                      "a,3.00 MiB,3.0,2.50,1250,503,vlad-hard,40,10.00\r\n");
  EXPECT_DOUBLE_EQ(*t.rows[0].cells[2].value, 0.0025);  // durations are held in seconds
}

TEST(FromResults, AutoLabelsFromConfigDifferences) {
  const std::vector<Json> rs = {MakeResult("d", 3, "vlad-hard", 0.5, 0.6, 0.7, 1, 1),
                                MakeResult("d", 1, "sap", 0.4, 0.5, 0.6, 1, 1),
                                MakeResult("d", 1, "vlad-hard", 0.4, 0.5, 0.6, 1, 1, "explicit")};
  std::vector<LoadedResult> lr;
  for (const auto& j : rs) lr.push_back({"", j, ""});
  EXPECT_EQ(ResultLabels(lr), (std::vector<std::string>{"order=3|agg=vlad-hard", "order=1|agg=sap", "explicit"}));
  // A single unlabelled result keeps its whole config string.
  EXPECT_EQ(ResultLabels({lr[0]})[0], rs[0]["config"].get<std::string>());
}

TEST(FromResults, Errors) {
  const Json a = MakeResult("d", 3, "vlad-hard", 0.5, 0.6, 0.7, 1, 1, "same");
  const Json b = MakeResult("d", 2, "vlad-hard", 0.5, 0.6, 0.7, 1, 1, "same");
  EXPECT_THROW_WITH(FromResults(std::vector<Json>{a, b}, TableSpec{}), "result #0", "result #1", "row 'same'");
  TableSpec map_spec;
  map_spec.columns = ColumnSpec::ParseList("R@1,mAP-medium");
  EXPECT_THROW_WITH(FromResults(std::vector<Json>{a}, map_spec), "column 'mAP-medium'", "'map.medium'");
  TableSpec r20;
  r20.columns = ColumnSpec::ParseList("R@20");
  EXPECT_THROW_WITH(FromResults(std::vector<Json>{a}, r20), "'recall.20'", "'recall' keys: 1, 5, 10");
  TableSpec rows;
  rows.rows = "options.nope";
  EXPECT_THROW_WITH(FromResults(std::vector<Json>{a}, rows), "result #0", "'options.nope'");
  TableSpec text_as_number;
  text_as_number.columns = ColumnSpec::ParseList("options.aggregation:f2");
  EXPECT_THROW_WITH(FromResults(std::vector<Json>{a}, text_as_number), "needs a number", "vlad-hard");
  Json no_recall = a;
  no_recall.erase("recall");
  EXPECT_THROW_WITH(FromResults(std::vector<Json>{no_recall}, TableSpec{}), "result #0", "missing field 'recall'");
  Json bad_recall = a;
  bad_recall["recall"]["1"] = 72.4;  // percent instead of a fraction
  EXPECT_THROW_WITH(FromResults(std::vector<Json>{bad_recall}, TableSpec{}), "recall.1 = 72.4", "fraction");
  EXPECT_THROW_WITH(ColumnSpec::Parse(":pct"), "empty source");
  EXPECT_THROW_WITH(FromResults(std::vector<Json>{}, TableSpec{}), "no results");
}

TEST(FromResults, MapColumnsMissingInSomeResults) {
  Json rox = MakeResult("roxford5k", 3, "vlad-hard", 0.9, 0.97, 1.0, 1, 1, "SegVLAD");
  rox["map"] = {{"medium", 0.55}, {"hard", 0.31}};
  const Json pitts = MakeResult("pitts30k", 3, "vlad-hard", 0.86, 0.94, 0.96, 1, 1, "SegVLAD");
  TableSpec spec;
  spec.column_group = "dataset.name";
  spec.columns = ColumnSpec::ParseList("R@1,mAP-medium");
  const ResultTable t = FromResults(std::vector<Json>{rox, pitts}, spec);
  EXPECT_EQ(t.columns[1].header, "mAP medium");
  EXPECT_DOUBLE_EQ(*t.rows[0].cells[1].value, 0.55);
  EXPECT_FALSE(t.rows[0].cells[3].value);
}

TEST(FromResults, PaperReferenceTable5) {
  // Table 5 (order x aggregation on Baidu): rows = order, columns = aggregation x {R@1, R@5}; the paper's
  // method comes from the column group (its aliases map vlad-hard -> SegVLAD, sap -> SAP), the setting from
  // options.regions.order ("order=3").
  const PaperReference paper = LoadPaperReference(PaperDir() / "table5_order_aggregation.yaml");
  const std::vector<Json> rs = {MakeResult("baidu_mall", 3, "vlad-hard", 0.7700, 0.93, 0.95, 1, 1),
                                MakeResult("baidu_mall", 3, "sap", 0.5, 0.78, 0.8, 1, 1),
                                MakeResult("baidu_mall", 0, "vlad-hard", 0.731, 0.899, 0.9, 1, 1)};
  TableSpec spec;
  spec.rows = "options.regions.order";
  spec.column_group = "options.aggregation";
  spec.columns = ColumnSpec::ParseList("R@1,R@5");
  spec.reference.paper = &paper;
  spec.reference.method = "group";
  spec.reference.dataset = "dataset.name";
  spec.reference.setting = "options.regions.order";
  spec.reference.aliases = {{"baidu_mall", "Baidu"}};
  const ResultTable t = FromResults(rs, spec);
  EXPECT_TRUE(t.warnings.empty()) << t.warnings[0];
  ASSERT_TRUE(t.rows[0].cells[0].reference);
  EXPECT_DOUBLE_EQ(*t.rows[0].cells[0].reference, 0.777);  // SegVLAD order 3 R@1 = 77.7 (.tex line 289)
  EXPECT_DOUBLE_EQ(*t.rows[0].cells[3].reference, 0.780);  // SAP order 3 R@5 = 78.0
  EXPECT_DOUBLE_EQ(*t.rows[1].cells[1].reference, 0.899);  // SegVLAD order 0 R@5 = 89.9
  EXPECT_FALSE(t.rows[1].cells[2].reference);              // SAP order 0 not run: no cell, no reference
  const std::string md = ToMarkdown(t);
  EXPECT_NE(md.find("77.0 (paper 77.7, -0.7)"), std::string::npos) << md;
  EXPECT_NE(md.find("50.0 (paper 49.8, +0.2)"), std::string::npos) << md;
}

TEST(FromResults, PaperObjectInResultOverrides) {
  const PaperReference paper = LoadPaperReference(PaperDir() / "table3_ood.yaml");
  Json a = MakeResult("synthdev", 3, "vlad-hard", 0.78, 0.93, 0.95, 1, 1, "ours on synth");
  a["paper"] = {{"table", "table3"}, {"method", "SegVLAD-PreT (D)"}, {"dataset", "Baidu"}};
  Json other = MakeResult("synthdev", 2, "vlad-hard", 0.7, 0.9, 0.95, 1, 1, "for another table");
  other["paper"] = {{"table", "table5"}, {"method", "SegVLAD"}};
  Json unmatched = MakeResult("synthdev", 1, "vlad-hard", 0.7, 0.9, 0.95, 1, 1, "Nobody");
  TableSpec spec;
  spec.columns = ColumnSpec::ParseList("R@1,R@5,storage");
  spec.reference.paper = &paper;
  const ResultTable t = FromResults(std::vector<Json>{a, other, unmatched}, spec);
  EXPECT_DOUBLE_EQ(*t.rows[0].cells[0].reference, 0.785);  // SegVLAD-PreT (D) Baidu 78.5/93.8
  EXPECT_DOUBLE_EQ(*t.rows[0].cells[1].reference, 0.938);
  EXPECT_FALSE(t.rows[1].cells[0].reference);  // paper.table names table5: no comparison, no warning
  EXPECT_FALSE(t.rows[2].cells[0].reference);
  ASSERT_FALSE(t.warnings.empty());
  bool names_nobody = false;
  for (const auto& w : t.warnings) names_nobody |= w.find("method 'Nobody'") != std::string::npos;
  EXPECT_TRUE(names_nobody);
}

TEST(LoadResults, FilesFoldersAndErrors) {
  const fs::path dir = test::TempDir();
  const fs::path folder = dir / "sweep";
  EnsureDir(folder);
  WriteFileAtomic(folder / "cell10.json", MakeResult("d", 1, "vlad-hard", 0.4, 0.5, 0.6, 1, 1, "ten").dump(1));
  WriteFileAtomic(folder / "cell2.json", MakeResult("d", 2, "vlad-hard", 0.4, 0.5, 0.6, 1, 1, "two").dump(1));
  WriteFileAtomic(folder / "manifest.json", R"({"cells": 2})");  // not a result: skipped
  WriteFileAtomic(folder / "notes.txt", "not json");
  const std::vector<LoadedResult> rs = LoadResults({folder});
  ASSERT_EQ(rs.size(), 2u);
  EXPECT_EQ(rs[0].path.filename(), "cell2.json");  // natural order
  EXPECT_EQ(rs[1].json["label"], "ten");
  EXPECT_EQ(LoadResults({folder / "cell10.json", folder}).size(), 3u);

  WriteFileAtomic(dir / "broken.json", "{\"config\": \"x\", ");
  EXPECT_THROW_WITH(LoadResults({dir / "broken.json"}), "broken.json", "malformed JSON");
  Json no_name = MakeResult("d", 1, "vlad-hard", 0.4, 0.5, 0.6, 1, 1);
  no_name["dataset"].erase("name");
  WriteFileAtomic(dir / "noname.json", no_name.dump());
  EXPECT_THROW_WITH(LoadResults({dir / "noname.json"}), "noname.json", "'dataset.name'");
  EXPECT_THROW_WITH(LoadResults({dir / "absent.json"}), "absent.json", "no such file");
  const fs::path empty = dir / "empty";
  EnsureDir(empty);
  EXPECT_THROW_WITH(LoadResults({empty}), "empty", "no result JSON");
}

TEST(Fields, FindPathAndValueText) {
  const Json j = Json::parse(R"({"a": {"b": [10, 2.5, "x"]}, "t": true})");
  EXPECT_EQ(FindPath(j, "a.b.0")->get<int>(), 10);
  EXPECT_EQ(ValueText(*FindPath(j, "a.b.1")), "2.5");
  EXPECT_EQ(ValueText(*FindPath(j, "a.b.2")), "x");
  EXPECT_EQ(ValueText(*FindPath(j, "t")), "true");
  EXPECT_EQ(FindPath(j, "a.b.3"), nullptr);
  EXPECT_EQ(FindPath(j, "a.c"), nullptr);
  EXPECT_EQ(FindPath(j, "t.x"), nullptr);
  EXPECT_EQ(ValueText(Json(0.2)), "0.2");
}

}  // namespace
}  // namespace vpr::report
