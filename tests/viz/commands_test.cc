// The subcommands wired to src/viz, run as a user would: show (queries and segments), report --html and
// datasets check --images.
#include <gtest/gtest.h>

#include "report/plot.h"
#include "test_support.h"
#include "util/strings.h"
#include "viz_world.h"

namespace vpr {
namespace {

report::ProcessResult Vprbench(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {VPRBENCH_BIN, "-q"};
  argv.insert(argv.end(), args.begin(), args.end());
  return report::RunProcess(argv, fs::current_path(), 300);
}

TEST(VizCommands, ShowReportAndImageCheckFromTheCommandLine) {
  const auto& w = test::TinyVizWorld();
  const fs::path out = test::TempDir();
  report::ProcessResult r = Vprbench({"show", w.segvlad().string(), "--queries", "3,17", "--out", (out / "show").string()});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, (out / "show" / "q0003.png").string() + "\n" + (out / "show" / "q0017.png").string() + "\n");
  EXPECT_TRUE(fs::exists(out / "show" / "q0017.png"));

  r = Vprbench({"show", w.segvlad().string(), "--queries", "99", "--out", (out / "show").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("query 99 is out of range"), std::string::npos) << r.output;

  const std::string image = "@00509.540@02000.000@synthtiny@q006@.jpg";
  r = Vprbench({"show", "--segments", image, "--dataset", (w.data / "dataset.yaml").string(), "--data-root",
                w.data.string(), "--order", "0..2", "--out", (out / "seg.png").string()});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "seg.png"));

  r = Vprbench({"report", w.segvlad().string(), w.anyloc().string(), "--out", (out / "report").string(), "--html"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(ReadFile(out / "report" / "table.html").find("<table class=\"results\">"), std::string::npos);

  r = Vprbench({"datasets", "check", (w.data / "dataset.yaml").string(), "--data-root", w.data.string(), "--images"});
  EXPECT_NE(r.output.find("database images: all 40 decode and are 224x168"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("query images: all 30 decode"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace vpr
