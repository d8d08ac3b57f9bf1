// Plot data and gnuplot script generation; gnuplot itself runs only when it is on PATH.
#include <gtest/gtest.h>

#include "report/plot.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr::report {
namespace {

fs::path PaperDir() { return fs::path(VPRBENCH_SOURCE_DIR) / "results" / "paper"; }

LoadedResult Point(const std::string& label, double r1, double storage_bytes, double ms, const std::string& ds = "d") {
  Json j;
  j["config"] = "c|" + label;
  j["label"] = label;
  j["dataset"] = {{"name", ds}};
  j["recall"] = {{"1", r1}, {"5", std::min(1.0, r1 + 0.1)}};
  j["storage_bytes"] = storage_bytes;
  j["retrieval_ms_per_query"] = ms;
  return {"", j, label};
}

std::vector<LoadedResult> Points() {
  return {Point("psi 1.0", 0.589, 3.0 * 1048576, 42.3), Point("psi \"0.4\"", 0.589, 0.5 * 1048576, 3.1),
          Point("global", 0.554, 1.0 * 1048576, 2.8, "other")};
}

TEST(Plot, StorageData) {
  PlotSpec spec;
  const PlotData d = BuildPlotData(Points(), spec);
  EXPECT_EQ(d.x_unit, "MiB");  // chosen from the largest storage
  EXPECT_EQ(d.x_label, "Storage (MiB)");
  EXPECT_EQ(d.y_label, "Recall@1 (%)");
  ASSERT_EQ(d.series.size(), 1u);
  ASSERT_EQ(d.series[0].points.size(), 3u);
  EXPECT_DOUBLE_EQ(d.series[0].points[0].x, 0.5);  // sorted by x
  EXPECT_DOUBLE_EQ(d.series[0].points[2].y, 58.9);
  EXPECT_EQ(GnuplotData(d),
            "# vprbench report plot data: x = Storage (MiB), y = Recall@1 (%)\n"
            "# columns: x y label\n"
            "# series 0: vprbench\n"
            "0.5 58.9 \"psi '0.4'\"\n"
            "1 55.4 \"global\"\n"
            "3 58.9 \"psi 1.0\"\n");
}

TEST(Plot, TimeSeriesAndScript) {
  PlotSpec spec;
  spec.x = PlotSpec::Axis::kTime;
  spec.series = "dataset";
  spec.log_x = true;
  spec.recall_k = 5;
  spec.title = "AmsterTime \"fig 8\"";
  const PlotData d = BuildPlotData(Points(), spec);
  EXPECT_EQ(d.x_label, "Retrieval time per query (ms)");
  ASSERT_EQ(d.series.size(), 2u);
  EXPECT_EQ(d.series[0].title, "d");
  EXPECT_EQ(d.series[1].title, "other");
  const std::string data = GnuplotData(d);
  EXPECT_NE(data.find("\n\n\n# series 1: other\n2.8 "), std::string::npos) << data;  // blocks: two blank lines
  const std::string gp = GnuplotScript(d, spec, "time_vs_r5.dat");
  EXPECT_EQ(spec.Stem(), "time_vs_r5");
  for (const char* s : {"set logscale x\n", "set title \"AmsterTime \\\"fig 8\\\"\"\n",
                        "set xlabel \"Retrieval time per query (ms)\"\n", "set ylabel \"Recall@5 (%)\"\n",
                        "strstrt(GPVAL_TERMINALS, \"pngcairo\")", "set terminal png noenhanced size 800,600",
                        "set output \"time_vs_r5.png\"\n", "set terminal svg noenhanced size 800,600\n",
                        "set output \"time_vs_r5.svg\"\nreplot\n",
                        "plot \"time_vs_r5.dat\" index 0 using 1:2 with linespoints pt 7 ps 1.2 title \"d\"",
                        "\"time_vs_r5.dat\" index 1 using 1:2:3 with labels"})
    EXPECT_NE(gp.find(s), std::string::npos) << "script lacks " << s << "\n" << gp;
  PlotSpec linear;
  EXPECT_EQ(GnuplotScript(BuildPlotData(Points(), linear), linear, "x.dat").find("logscale"), std::string::npos);
}

TEST(Plot, LogAxisDropsNonPositiveAndErrors) {
  std::vector<LoadedResult> rs = Points();
  rs.push_back(Point("instant", 0.1, 0, 0));
  PlotSpec spec;
  spec.x = PlotSpec::Axis::kTime;
  spec.log_x = true;
  const PlotData d = BuildPlotData(rs, spec);
  EXPECT_EQ(d.series[0].points.size(), 3u);
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_NE(d.warnings[0].find("'instant'"), std::string::npos);
  LoadedResult no_storage = Point("x", 0.5, 1, 1);
  no_storage.json.erase("storage_bytes");
  EXPECT_THROW_WITH(BuildPlotData({no_storage}, PlotSpec{}), "storage_bytes");
  PlotSpec r10;
  r10.recall_k = 10;
  EXPECT_THROW_WITH(BuildPlotData(Points(), r10), "recall.10");
}

TEST(Plot, PaperPointsFromTable8) {
  const PaperReference t8 = LoadPaperReference(PaperDir() / "table8_iou_filtering.yaml");
  PlotSpec spec;
  spec.paper = &t8;
  spec.paper_dataset = "AmsterTime";
  const PlotData d = BuildPlotData(Points(), spec);
  ASSERT_EQ(d.series.size(), 3u);
  EXPECT_EQ(d.series[1].title, "paper: SALAD");
  EXPECT_EQ(d.series[2].title, "paper: SegVLAD");
  EXPECT_EQ(d.x_unit, "MiB");  // the largest storage is the paper's 0.98 GiB < 1 GiB
  ASSERT_EQ(d.series[2].points.size(), 5u);
  EXPECT_EQ(d.series[2].points[0].label, "psi=0.2");
  EXPECT_NEAR(d.series[2].points[0].x, 0.03 * 1024, 1e-9);
  EXPECT_DOUBLE_EQ(d.series[2].points[0].y, 54.0);
  EXPECT_NEAR(d.series[2].points[4].x, 0.98 * 1024, 1e-9);
}

TEST(Plot, RunProcess) {
  const ProcessResult ok = RunProcess({"sh", "-c", "echo hello; echo oops >&2; exit 3"}, test::TempDir(), 30);
  EXPECT_EQ(ok.exit_code, 3);
  EXPECT_FALSE(ok.timed_out);
  EXPECT_NE(ok.output.find("hello"), std::string::npos);
  EXPECT_NE(ok.output.find("oops"), std::string::npos);
  // stdin is /dev/null: a program waiting for input ends at once instead of hanging.
  EXPECT_EQ(RunProcess({"cat"}, "", 30).exit_code, 0);
  const ProcessResult slow = RunProcess({"sleep", "30"}, "", 1);
  EXPECT_TRUE(slow.timed_out);
  EXPECT_EQ(RunProcess({"/nonexistent/program"}, "", 5).exit_code, 127);
}

TEST(Plot, WriteWithoutRunning) {
  const fs::path dir = test::TempDir();
  const PlotOutcome o = WritePlot(Points(), PlotSpec{}, dir, /*run=*/false);
  EXPECT_FALSE(o.ran);
  EXPECT_TRUE(fs::exists(dir / "storage_vs_r1.gp"));
  EXPECT_TRUE(fs::exists(dir / "storage_vs_r1.dat"));
  EXPECT_FALSE(fs::exists(dir / "storage_vs_r1.png"));
  EXPECT_NE(o.message.find("gnuplot storage_vs_r1.gp"), std::string::npos) << o.message;
}

TEST(Plot, GnuplotDrawsPngAndSvg) {
  if (!FindOnPath("gnuplot")) GTEST_SKIP() << "gnuplot is not on PATH";
  const fs::path dir = test::TempDir();
  PlotSpec spec;
  spec.log_x = true;
  const PlotOutcome o = WritePlot(Points(), spec, dir);
  EXPECT_TRUE(o.ran) << o.message;
  EXPECT_TRUE(fs::is_regular_file(o.png));
  EXPECT_GT(fs::file_size(o.png), 1000u);
  EXPECT_TRUE(fs::is_regular_file(o.svg));
  const std::string svg = ReadFile(o.svg);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("global"), std::string::npos);  // a point label
}

}  // namespace
}  // namespace vpr::report
