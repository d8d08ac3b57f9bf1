// Every kind of artefact a run keeps (descriptor parts, the fitted PCA's info and model, matches and their search
// time, a built vocabulary, cell results), attacked three ways in a copy of a finished run: truncated, one byte
// flipped, swapped for the same file of another cell. Each attack is reported in one line naming the file and the
// problem, the artefact is recomputed (a rerun reports nothing), and the results equal the untouched run's.
#include <gtest/gtest.h>

#include <functional>

#include "experiment/run_file.h"
#include "experiment/seal.h"
#include "test_support.h"
#include "tiny_world.h"
#include "util/strings.h"

namespace vpr {
namespace {

const fs::path& World() { return test::TinyWorld("synth-tiny-attack"); }

// Two cells with their own descriptors and PCA fits (o1, o3) and two with built vocabularies (two seeds).
RunFileOptions Sweep(const fs::path& dir, const fs::path& out) {
  if (!fs::exists(dir / "attack.yaml"))
    test::WriteTinyRunFile(dir / "attack.yaml", "attack", R"(  - label: o1
    regions: {order: 1}
  - label: o3
    regions: {order: 3}
  - label: built
    vocabulary: build-map
    vocabulary_options: {clusters: 8, iterations: 4}
    regions: {order: 0}
    pca: {enabled: false}
  - label: built2
    vocabulary: build-map
    vocabulary_options: {clusters: 8, iterations: 4, seed: 7}
    regions: {order: 0}
    pca: {enabled: false}
)");
  RunFileOptions o = test::TinyRunOptions(dir / "attack.yaml", World(), out);
  o.threads = 1;
  o.part_bytes = 4096;  // several parts per split
  return o;
}

struct Attack {
  std::string name;
  std::function<void(const fs::path& file, const fs::path& foreign)> apply;
};

void Truncate(const fs::path& f, const fs::path&) {
  std::string b = ReadFile(f);
  b.resize(b.size() * 2 / 3);
  WriteFileAtomic(f, b);
}
void Flip(const fs::path& f, const fs::path&) {
  std::string b = ReadFile(f);
  b[b.size() / 2] = static_cast<char>(b[b.size() / 2] ^ 0x01);
  WriteFileAtomic(f, b);
}
void Swap(const fs::path& f, const fs::path& foreign) {
  fs::copy_file(foreign, f, fs::copy_options::overwrite_existing);
  std::error_code ec;
  if (fs::exists(foreign.string() + ".seal", ec))
    fs::copy_file(foreign.string() + ".seal", f.string() + ".seal", fs::copy_options::overwrite_existing);
}

struct Kind {
  std::string name;
  fs::path file, foreign;         // relative to the output folder
  std::string truncated, flipped, swapped;  // what the report says
  fs::path reported_on_swap;      // the file the swap is reported on (the side seal for side-sealed files)
};

fs::path FirstMatch(const fs::path& dir, const std::string& prefix, const std::string& ext) {
  std::vector<fs::path> all;
  for (const auto& e : fs::directory_iterator(dir))
    if (StartsWith(e.path().filename().string(), prefix) && e.path().extension() == ext) all.push_back(e.path());
  std::sort(all.begin(), all.end());
  if (all.empty()) ADD_FAILURE() << "no " << prefix << "*" << ext << " in " << dir;
  return all.empty() ? fs::path() : all.front();
}

void RemoveResults(const fs::path& out) {
  for (const auto& e : fs::directory_iterator(out))
    if (e.path().extension() == ".json") fs::remove(e.path());
}

TEST(ArtefactAttacks, EveryKindIsReportedRecomputedAndNeverUsed) {
  const fs::path dir = test::TempDir();
  const fs::path ref = dir / "ref";
  const RunFileOptions ro = Sweep(dir, ref);
  RunConfigFile(ro);
  const RunPlan plan = PlanRunFile(ro);
  auto dirs = [&](size_t cell) {
    return CellArtefactDirs(plan.dataset, plan.cells[cell].config, plan.ctx, plan.run_options.work_dir);
  };
  auto rel = [&](const fs::path& p) { return fs::relative(p, ref); };
  const CellArtefacts o1 = dirs(0), o3 = dirs(1);
  std::vector<fs::path> vocabs;
  for (const auto& e : fs::directory_iterator(ref / "work" / plan.dataset.name))
    if (StartsWith(e.path().filename().string(), "vocab-")) vocabs.push_back(e.path() / "c_centers.pt");
  ASSERT_EQ(vocabs.size(), 2u);
  const fs::path part = FirstMatch(o1.descriptors, "db-", ".bin");
  const fs::path qpart = FirstMatch(o1.descriptors, "q-", ".bin");
  const fs::path matches = FirstMatch(o1.descriptors, "matches-", ".bin");
  const fs::path search_time = FirstMatch(o1.descriptors, "matches-", ".json");
  const std::string sealed_trunc = "truncated or extended", sealed_flip = "corrupt (checksum mismatch)",
                    foreign = "foreign (computed from other inputs", side = "truncated or corrupt";
  const std::vector<Kind> kinds = {
      {"database descriptor part", rel(part), rel(o3.descriptors / part.filename()), sealed_trunc, sealed_flip, foreign, {}},
      {"query descriptor part", rel(qpart), rel(o3.descriptors / qpart.filename()), sealed_trunc, sealed_flip, foreign, {}},
      {"PCA info", rel(o1.pca / "pca.json"), rel(o3.pca / "pca.json"), sealed_trunc, sealed_flip, foreign, {}},
      {"PCA model", rel(o1.pca / "pca.pkl"), rel(o3.pca / "pca.pkl"), side, side, foreign, rel(o1.pca / "pca.pkl.seal")},
      {"matches", rel(matches), rel(o3.descriptors / matches.filename()), sealed_trunc, sealed_flip, foreign, {}},
      {"search time", rel(search_time), rel(o3.descriptors / search_time.filename()), sealed_trunc, sealed_flip, foreign, {}},
      {"vocabulary", rel(vocabs[0]), rel(vocabs[1]), side, side, foreign, rel(vocabs[0].string() + ".seal")},
      {"cell result", "o1.json", "o3.json", "not sealed (truncated", sealed_flip, "a result of another configuration", {}},
  };
  const std::vector<Attack> attacks = {{"truncate", Truncate}, {"flip a byte", Flip}, {"swap in a foreign one", Swap}};
  int n = 0;
  for (const Kind& k : kinds)
    for (size_t a = 0; a < attacks.size(); ++a) {
      SCOPED_TRACE(k.name + ": " + attacks[a].name);
      const fs::path out = dir / fmt::format("case{:02d}", n++);
      fs::copy(ref, out, fs::copy_options::recursive);
      ASSERT_TRUE(fs::exists(out / k.file) && fs::exists(out / k.foreign));
      if (k.name != "cell result") RemoveResults(out);  // so that the cells read their artefacts
      attacks[a].apply(out / k.file, out / k.foreign);
      TakeArtefactReports();
      RunConfigFile(Sweep(dir, out));
      const std::vector<std::string> reports = TakeArtefactReports();
      const fs::path named = out / (a == 2 && !k.reported_on_swap.empty() ? k.reported_on_swap : k.file);
      const std::string& problem = a == 0 ? k.truncated : a == 1 ? k.flipped : k.swapped;
      const bool found = std::any_of(reports.begin(), reports.end(), [&](const std::string& r) {
        return r.find(fmt::format("'{}'", named.string())) != std::string::npos && r.find(problem) != std::string::npos;
      });
      EXPECT_TRUE(found) << "no report naming '" << named.string() << "' with '" << problem << "' in:\n"
                         << Join(reports, "\n");
      test::ExpectSameResults(out, ref);
      // Recomputed: a second pass over the same artefacts finds nothing wrong.
      RemoveResults(out);
      RunConfigFile(Sweep(dir, out));
      EXPECT_EQ(Join(TakeArtefactReports(), "\n"), "");
      test::ExpectSameResults(out, ref);
      fs::remove_all(out);
    }
}

}  // namespace
}  // namespace vpr
