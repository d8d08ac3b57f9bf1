// The HTML page: self-contained (every image a data: URI), and rendered by headless Chromium with its tables
// and images in the DOM. Skipped (with the reason) only when no chromium is installed; CI installs it through
// DEB_PACKAGES.
#include <gtest/gtest.h>

#include <cctype>

#include "experiment/runner.h"
#include "report/experiment_report.h"
#include "report/plot.h"
#include "report/results.h"
#include "test_support.h"
#include "viz/html.h"
#include "viz_world.h"

namespace vpr::viz {
namespace {

std::optional<fs::path> Chromium() {
  for (const char* name : {"chromium", "chromium-browser"})
    if (auto p = report::FindOnPath(name)) return p;
  return std::nullopt;
}

// The DOM Chromium builds from the page (--dump-dom), with a fresh profile folder.
std::string RenderedDom(const fs::path& page) {
  const fs::path profile = page.parent_path() / "chromium-profile";  // fresh for every run
  fs::remove_all(profile);
  EnsureDir(profile);
  const report::ProcessResult r = report::RunProcess(
      {Chromium()->string(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
       "--disable-component-update", "--disable-sync", "--no-first-run", "--user-data-dir=" + profile.string(),
       "--dump-dom", "file://" + fs::absolute(page).string()},
      profile, 120);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return r.output;
}

size_t Count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

// <img> elements whose source is an embedded image of the given type (at least 100 base64 characters).
size_t EmbeddedImages(const std::string& dom, const std::string& mime) {
  const std::string prefix = "src=\"data:" + mime + ";base64,";
  size_t n = 0;
  for (size_t p = dom.find("<img"); p != std::string::npos; p = dom.find("<img", p + 1)) {
    const size_t end = dom.find('>', p), src = dom.find(prefix, p);
    if (src == std::string::npos || src > end) continue;
    size_t q = src + prefix.size(), len = 0;
    while (q < dom.size() && (std::isalnum(static_cast<unsigned char>(dom[q])) || dom[q] == '+' || dom[q] == '/' || dom[q] == '='))
      ++q, ++len;
    if (q < dom.size() && dom[q] == '"' && len >= 100) ++n;
  }
  return n;
}

TEST(HtmlPage, ResultsPageIsSelfContainedAndRendersTableAndGalleryInChromium) {
  const auto& w = test::TinyVizWorld();
  const std::vector<report::LoadedResult> results = report::LoadResults({w.segvlad(), w.anyloc()});
  HtmlReport page;
  page.title = "viz test";
  page.tables.push_back(report::FromResults(results, report::TableSpec{}));
  const fs::path dir = test::TempDir();
  GalleryOptions go;
  go.pictures_dir = dir / "gallery";
  page.gallery = ResultsGallery({w.segvlad(), w.anyloc()}, go, &page.notes);
  ASSERT_GE(page.gallery.size(), 4u);
  WriteHtml(dir / "page.html", page);
  const std::string html = ReadFile(dir / "page.html");
  EXPECT_EQ(EmbeddedImages(html, "image/png"), page.gallery.size());
  EXPECT_EQ(html.find("src=\"file:"), std::string::npos);
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);  // nothing fetched from anywhere
  EXPECT_EQ(html.find("href="), std::string::npos);
  EXPECT_EQ(html.find("stand-in"), std::string::npos);  // these are not stand-in results
  if (!Chromium()) GTEST_SKIP() << "chromium is not installed (DEB_PACKAGES installs it); the page was checked as text";
  fs::remove_all(dir / "gallery");  // the page needs nothing beside itself
  const std::string dom = RenderedDom(dir / "page.html");
  EXPECT_EQ(Count(dom, "<table class=\"results\">"), 1u) << dom.substr(0, 2000);
  EXPECT_NE(dom.find(">SegVLAD o1</th>"), std::string::npos);
  EXPECT_NE(dom.find(">AnyLoc</th>"), std::string::npos);
  EXPECT_EQ(EmbeddedImages(dom, "image/png"), page.gallery.size());
  EXPECT_NE(dom.find("Best query 1 of SegVLAD o1"), std::string::npos);
}

TEST(HtmlPage, ExperimentPageHasTablePlotsGalleryAndTheStandInMark) {
  const fs::path out = test::TempDir();
  ExperimentRunOptions o;
  o.stand_in = true;
  o.out = out.string();
  o.threads = 2;
  const fs::path file = ProjectSourceDir() / "experiments" / "quickstart.yaml";
  const ExperimentPlan plan = PlanExperiment(file, o);
  RunExperiment(plan, o);
  const auto results = report::ReadPlanResults(plan);
  ASSERT_EQ(results.size(), 5u);
  const auto files = report::WriteExperimentReport(plan, results, out / "report");
  const fs::path page = WriteExperimentHtml(plan, results, files, out / "report", {});
  EXPECT_EQ(page, out / "report" / "quickstart.html");
  const std::string html = ReadFile(page);
  const bool plots = report::FindOnPath("gnuplot").has_value();
  EXPECT_GE(EmbeddedImages(html, "image/png"), 4u + (plots ? 3u : 0u));
  EXPECT_NE(html.find("id=\"stand-in\""), std::string::npos);
  if (!Chromium()) GTEST_SKIP() << "chromium is not installed (DEB_PACKAGES installs it); the page was checked as text";
  fs::remove_all(out / "report" / "gallery");
  const std::string dom = RenderedDom(page);
  EXPECT_EQ(Count(dom, "<table class=\"results\">"), 1u);
  for (const char* row : {">SegVLAD o0</th>", ">SegVLAD o3</th>", ">AnyLoc global VLAD</th>"})
    EXPECT_NE(dom.find(row), std::string::npos) << row;
  EXPECT_NE(dom.find("Stand-in results"), std::string::npos);
  EXPECT_GE(EmbeddedImages(dom, "image/png"), 4u + (plots ? 3u : 0u));
  EXPECT_NE(dom.find("Disagreement 1"), std::string::npos);
}

}  // namespace
}  // namespace vpr::viz
