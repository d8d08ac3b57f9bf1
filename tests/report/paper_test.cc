// results/paper/*.yaml: every file loads, and spot checks against the paper's LaTeX source (line numbers of
// /work/shared/paper/revisit-anything-segvlad.tex given beside each value).
#include <gtest/gtest.h>

#include <set>

#include "report/paper.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr::report {
namespace {

fs::path PaperDir() { return fs::path(VPRBENCH_SOURCE_DIR) / "results" / "paper"; }

const PaperReference& Table(int number) {
  static const std::vector<PaperReference> all = LoadPaperReferences(PaperDir());
  for (const auto& r : all)
    if (r.number == number) return r;
  throw std::runtime_error("no table " + std::to_string(number));
}

TEST(PaperReference, EveryFileLoads) {
  const std::vector<PaperReference> all = LoadPaperReferences(PaperDir());
  ASSERT_EQ(all.size(), 12u);  // SPEC section 4: tables 1-7 and supplementary tables 8-12
  std::set<int> numbers;
  std::set<std::string> ids;
  for (const auto& r : all) {
    numbers.insert(r.number);
    ids.insert(r.id);
    EXPECT_EQ(r.id, "table" + std::to_string(r.number)) << r.path;
    EXPECT_EQ(r.supplementary, r.number >= 8) << r.path;
    EXPECT_FALSE(r.caption.empty()) << r.path;
    EXPECT_FALSE(r.latex_label.empty()) << r.path;
    EXPECT_FALSE(r.entries.empty()) << r.path;
  }
  EXPECT_EQ(numbers.size(), 12u);
  EXPECT_EQ(*numbers.begin(), 1);
  EXPECT_EQ(*numbers.rbegin(), 12);
  // Entry counts follow the printed grids: rows x columns (x 2 for R@1/R@5 cells).
  const std::map<int, size_t> counts = {{1, 8 * 7}, {2, 9 * 8 * 2}, {3, 9 * 5 * 2}, {4, 4},  {5, 4 * 2 * 2}, {6, 3 * 2 * 2},
                                        {7, 5 * 4}, {8, 6 * 11},    {9, 3 * 2 * 2}, {10, 4 * 6}, {11, 2 * 2 * 2}, {12, 4 * 4}};
  for (const auto& [n, c] : counts) EXPECT_EQ(Table(n).entries.size(), c) << "table " << n;
}

TEST(PaperReference, SpotChecksAgainstTheTex) {
  // Table 2, line 201: SegVLAD-FineT (M) & \textbf{93.1}/\textbf{96.8} (Pitts-30K).
  EXPECT_DOUBLE_EQ(Table(2).Value("SegVLAD-FineT (M)", "Pitts30K", "R@1"), 93.1);
  EXPECT_EQ(Table(2).Get("SegVLAD-FineT (M)", "Pitts30K", "R@1").mark, "bold");
  // Line 195: AnyLoc, RP6k Hard {11.4}/44.3; line 193: MixVPR RP6k Med 94.3/100.
  EXPECT_DOUBLE_EQ(Table(2).Value("AnyLoc", "RParis6k-Hard", "R@5"), 44.3);
  EXPECT_EQ(Table(2).Get("MixVPR", "RParis6k-Medium", "R@5").printed, "100");
  // Line 194: EigenPlaces SF-XL Val \textbf{96.4/98.2}.
  EXPECT_EQ(Table(2).Get("EigenPlaces", "SF-XL-Val", "R@5").mark, "bold");
  // Table 3, line 230: SegVLAD-FineT (D) 17Places \textbf{95.3/}97.8 (only R@1 bold); line 221: CosPlace InsideOut 0.2/2.0.
  EXPECT_DOUBLE_EQ(Table(3).Value("SegVLAD-FineT (D)", "17Places", "R@5"), 97.8);
  EXPECT_EQ(Table(3).Get("SegVLAD-FineT (D)", "17Places", "R@5").mark, "");
  EXPECT_EQ(Table(3).Get("SegVLAD-FineT (D)", "17Places", "R@1").mark, "bold");
  EXPECT_DOUBLE_EQ(Table(3).Value("CosPlace", "InsideOut", "R@1"), 0.2);
  // Table 4, line 262: Global-to-Global 86.4; Segment-to-Global printed 30.0.
  EXPECT_DOUBLE_EQ(Table(4).Value("Global-to-Global", "Baidu-OOI", "R@1"), 86.4);
  EXPECT_EQ(Table(4).Get("Segment-to-Global", "Baidu-OOI", "R@1").printed, "30.0");
  // Table 5, line 288: order 2, SAP 53.2/81.3.
  EXPECT_DOUBLE_EQ(Table(5).Value("SAP", "Baidu", "R@5", "order=2"), 81.3);
  // Table 6, line 305: Max Sim AmsterTime 34.4/62.4; line 306: Ours Baidu \textbf{78.5}/93.8 (alias simw -> Ours).
  EXPECT_DOUBLE_EQ(Table(6).Value("MaxSim", "AmsterTime", "R@1"), 34.4);
  EXPECT_DOUBLE_EQ(Table(6).Value("simw", "Baidu", "R@5"), 93.8);
  // Table 7, line 362: 128x128 patches, ~~~4924 database segments.
  EXPECT_DOUBLE_EQ(Table(7).Value("Patch", "AmsterTime", "NumSegDb", "patch=128x128"), 4924);
  // Table 8, line 429: psi 1.0, Pitts30K storage 6.65, time 251.1; line 419: SALAD Dim 8448.
  EXPECT_DOUBLE_EQ(Table(8).Value("SegVLAD", "Pitts30K", "Time", "psi=1.0"), 251.1);
  EXPECT_DOUBLE_EQ(Table(8).Value("SegVLAD", "Pitts30K", "Storage", "psi=1.0"), 6.65);
  EXPECT_DOUBLE_EQ(Table(8).Value("SALAD", "", "Dim"), 8448);
  EXPECT_EQ(Table(8).Metric("Storage")->unit, "GiB");
  // Table 9, line 459: Local AmsterTime 42.2/66.1.
  EXPECT_DOUBLE_EQ(Table(9).Value("Local (Pixel/Point)", "AmsterTime", "R@5"), 66.1);
  // Table 10, line 482: FastSAM at 480x640, 0.32 s; line 478: AnyLoc prints - for the segmentation time.
  EXPECT_DOUBLE_EQ(Table(10).Value("SegVLAD with FastSAM", "Baidu", "SegTime", "resolution=480x640"), 0.32);
  EXPECT_FALSE(Table(10).Get("AnyLoc", "Baidu", "SegTime").value);
  EXPECT_EQ(Table(10).Get("AnyLoc", "Baidu", "SegTime").printed, "-");
  EXPECT_EQ(Table(10).Get("AnyLoc", "Baidu", "Scope").text, "Global");
  // Table 11, line 518: SoftVLAD Pitts30K printed "93".
  EXPECT_DOUBLE_EQ(Table(11).Value("SoftVLAD", "Pitts30K", "R@1"), 93);
  EXPECT_EQ(Table(11).Get("SoftVLAD", "Pitts30K", "R@1").printed, "93");
  // Table 12, line 542: SegVLAD on RADIOv2 \textit{52.9}.
  EXPECT_DOUBLE_EQ(Table(12).Value("SegVLAD", "AmsterTime", "R@1", "backbone=RADIOv2"), 52.9);
  EXPECT_EQ(Table(12).Get("SegVLAD", "AmsterTime", "R@1", "backbone=RADIOv2").mark, "italic");
  EXPECT_EQ(Table(12).Get("AnyLoc", "AmsterTime", "Params").printed, "1.1B");
  // Table 1, lines 617-621: MSLS CPH 6315 / 242 (as printed; SPEC section 3 on the README swap), MSLS SF 1.1M segments.
  EXPECT_DOUBLE_EQ(Table(1).Value("", "MSLS-CPH", "db_images"), 6315);
  EXPECT_DOUBLE_EQ(Table(1).Value("", "MSLS-SF", "query_images"), 498);
  EXPECT_DOUBLE_EQ(Table(1).Value("", "MSLS-SF", "db_segments"), 1.1e6);
  EXPECT_EQ(Table(1).Get("", "MSLS-SF", "db_segments").printed, "1.1M");
  EXPECT_EQ(Table(1).Get("", "Baidu", "resolution").text, "480x640");
}

TEST(PaperReference, LookupNormalisesNames) {
  EXPECT_DOUBLE_EQ(Table(2).Value("segvlad-pret (d)", "pitts-30k", "r@5"), 94.2);  // line 198: 86.7/94.2
  EXPECT_EQ(Table(2).Find("SegVLAD-PreT", "Pitts30K", "R@1"), nullptr);             // (D) and (M) differ
  EXPECT_THROW_WITH(Table(2).Get("NetVLAD", "Pitts30K", "R@1"), "table2_outdoor.yaml", "method 'NetVLAD'",
                    "methods 'CosPlace'", "datasets 'Pitts30K'");
  EXPECT_THROW_WITH(Table(10).Value("AnyLoc", "Baidu", "SegTime"), "printed as '-'", "not a number");
  EXPECT_DOUBLE_EQ(PaperToCanonical(*Table(8).Metric("Storage"), 0.5), 0.5 * 1073741824.0);
  EXPECT_DOUBLE_EQ(PaperToCanonical(*Table(8).Metric("Time"), 2.5), 0.0025);
  EXPECT_DOUBLE_EQ(PaperToCanonical(*Table(8).Metric("R@1"), 58.9), 0.589);
  EXPECT_EQ(NormalizeKey("SegVLAD-PreT (D)"), "segvladpretd");
}

TEST(PaperReference, PaperTableAsPrinted) {
  const std::string md = ToMarkdown(PaperTable(Table(5)));
  EXPECT_NE(md.find("| Method            | Baidu R@1 | Baidu R@5 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| SAP [order=2]     |      53.2 |      81.3 |"), std::string::npos) << md;
  const std::string t1 = ToCsv(PaperTable(Table(1)));
  EXPECT_NE(t1.find("Dataset,db_images,query_images,db_segments"), std::string::npos) << t1;
  EXPECT_NE(t1.find("MSLS-SF,12556,498,1.1M,43k,89,87,480x640\r\n"), std::string::npos) << t1;
  const std::string t8 = ToCsv(PaperTable(Table(8)));
  EXPECT_NE(t8.find("Method,Dim,AmsterTime N_db"), std::string::npos) << t8;
  EXPECT_NE(t8.find("SALAD,8448,1231,55.4,75.6,0.08,2.8,10000,92.6,96.5,0.62,25.1\r\n"), std::string::npos) << t8;
}

void ExpectLoadError(const std::string& yaml, std::initializer_list<const char*> parts) {
  const fs::path p = test::TempDir() / "bad.yaml";
  WriteFileAtomic(p, yaml);
  try {
    LoadPaperReference(p);
    ADD_FAILURE() << "no error for:\n" << yaml;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.yaml"), std::string::npos) << what;
    for (const char* s : parts) EXPECT_NE(what.find(s), std::string::npos) << "'" << what << "' lacks '" << s << "'";
  }
}

TEST(PaperReference, ValidationErrors) {
  const std::string head = "schema: vprbench-paper-table/1\nid: t\nnumber: 1\nmetrics:\n  R@1: {unit: percent}\nentries:\n";
  ExpectLoadError(head + "  - {method: A, dataset: D, metric: R@5, value: 1}\n", {":7:", "metric 'R@5'"});
  ExpectLoadError(head + "  - {method: A, dataset: D, metric: R@1, value: 1}\n  - {method: a, dataset: d, metric: R@1, value: 2}\n",
                  {":8:", "repeats the entry of line 7"});
  ExpectLoadError(head + "  - {method: A, dataset: D, metric: R@1, value: high}\n", {"value", "high"});
  ExpectLoadError(head + "  - {method: A, dataset: D, metric: R@1, value: 1, colour: red}\n", {"unknown entry key 'colour'"});
  ExpectLoadError(head + "  - {method: A, dataset: D, metric: R@1}\n", {"no 'value'"});
  ExpectLoadError("schema: other\nid: t\n", {"schema 'other'"});
  ExpectLoadError("schema: vprbench-paper-table/1\nid: t\nnumber: 1\nmetrics:\n  R@1: {unit: furlong}\nentries: []\n",
                  {"unit 'furlong'"});
  ExpectLoadError("entries: [", {"YAML syntax error"});
}

}  // namespace
}  // namespace vpr::report
