#include "experiment/runner.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <functional>
#include <numeric>
#include <set>

#include "experiment/run_file.h"
#include "experiment/seal.h"
#include "experiment/stand_in.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/log.h"
#include "util/progress.h"
#include "util/strings.h"
#include "util/thread_pool.h"

#ifndef VPRBENCH_SOURCE_DIR
#define VPRBENCH_SOURCE_DIR "."
#endif

namespace vpr {

fs::path ProjectSourceDir() { return VPRBENCH_SOURCE_DIR; }

namespace {

std::string FlowText(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

bool HasParts(const fs::path& dir, const std::string& prefix) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return false;
  for (const auto& f : fs::directory_iterator(dir, ec))
    if (StartsWith(f.path().filename().string(), prefix + "-") && f.path().extension() == ".bin") return true;
  return false;
}

// The stand-in replaces the dataset the node names (a name, or {extends: name, ...overrides}).
YAML::Node StandInNode(const YAML::Node& node, const std::map<std::string, fs::path>& standins) {
  if (node.IsScalar()) return YAML::Node(standins.at(node.Scalar()).string());
  YAML::Node n = YAML::Clone(node);
  n["extends"] = standins.at(node["extends"].Scalar()).string();
  return n;
}

std::string BaseName(const YAML::Node& node) { return node.IsScalar() ? node.Scalar() : node["extends"].Scalar(); }

fs::path OutDirOf(const Experiment& exp, const ExperimentRunOptions& o) {
  return !o.out.empty() ? fs::path(o.out)
                        : (o.stand_in ? fs::path("results") / "stand-in" / exp.name : fs::path("results") / exp.name);
}

}  // namespace

fs::path ExperimentOutDir(const fs::path& file, const ExperimentRunOptions& o) { return OutDirOf(LoadExperiment(file), o); }

size_t ExperimentPlan::todo() const {
  size_t n = 0;
  for (const auto& c : cells) n += c.done ? 0 : 1;
  return n;
}

ExperimentPlan PlanExperiment(const fs::path& file, const ExperimentRunOptions& o) {
  ExperimentPlan plan;
  auto exp = std::make_shared<Experiment>(LoadExperiment(file));
  plan.experiment = exp;
  plan.stand_in = o.stand_in;
  // Stand-in worlds are small (D = 64, a few hundred segments): a PCA of 32 components, fitted on them.
  YAML::Node extra;
  if (o.stand_in) {
    extra = YAML::Load("{pca: {components: 32, model: ''}}");
    if (exp->stand_in_pipeline) extra = MergeYaml(extra, exp->stand_in_pipeline);
  }
  std::vector<ExperimentCell> cells = ExpandExperiment(*exp, o.overrides, extra, &plan.unavailable);
  if (!o.only.empty()) {
    std::vector<std::string> labels;
    for (const auto& c : cells) labels.push_back(c.label);
    for (const auto& l : o.only)
      if (std::find(labels.begin(), labels.end(), l) == labels.end())
        ThrowConfig("--only '{}': no such cell in '{}'{}", l, file.string(), DidYouMean(l, labels));
    std::erase_if(cells, [&](const ExperimentCell& c) { return std::find(o.only.begin(), o.only.end(), c.label) == o.only.end(); });
  }
  plan.ctx = MakeDatasetContext(o.data_root, o.datasets_dir, o.vocab_root);
  if (plan.ctx.data_root.empty()) plan.ctx.data_root = fs::current_path();
  plan.out_dir = OutDirOf(*exp, o);
  plan.work_dir = o.work_dir.empty() ? plan.out_dir / "work" : fs::path(o.work_dir);
  plan.threads = ResolveThreads(o.threads > 0 ? o.threads : exp->threads);
  if (!exp->paper.empty()) {
    plan.paper_file = exp->paper.is_absolute() ? exp->paper : ProjectSourceDir() / exp->paper;
    try {
      const YAML::Node p = YAML::Load(ReadFile(plan.paper_file));
      plan.paper_table = p["id"] ? p["id"].as<std::string>() : "";
    } catch (const YAML::Exception&) {
      ThrowConfig("{}: paper: cannot read '{}'", file.string(), plan.paper_file.string());
    }
  }

  // Dataset names must be known descriptors (a typo gets a suggestion).
  const std::vector<std::string> known = KnownDatasets(plan.ctx);
  for (const auto& d : exp->datasets) {
    if (d.descriptor.IsScalar() && d.descriptor.Scalar() != d.name) continue;  // a descriptor file
    try {
      ResolveDescriptor(YAML::Node(d.name), plan.ctx);
    } catch (const Error& err) {
      ThrowConfig("{}:{}: dataset '{}': {}{}", file.string(), d.line, d.name, err.what(), DidYouMean(d.name, known));
    }
  }
  std::map<std::string, fs::path> standins;
  if (o.stand_in) {
    StandInOptions so;
    const char* env = std::getenv("VPRBENCH_STANDIN_DIR");
    so.dir = !o.stand_in_dir.empty() ? fs::path(o.stand_in_dir) : env && *env ? fs::path(env) : plan.out_dir / "stand-in-worlds";
    so.synth = exp->stand_in_world;
    for (const auto& d : exp->datasets)
      standins[BaseName(d.descriptor)] = WriteStandIn(YAML::Node(BaseName(d.descriptor)), plan.ctx, so);
  }

  for (auto& c : cells) {
    PlannedCell pc;
    pc.result_file = plan.out_dir / c.result;
    YAML::Node node = o.stand_in ? StandInNode(c.descriptor, standins) : c.descriptor;
    // A relative descriptor path that is not beside the experiment is looked up under the data root.
    if (!o.stand_in && node.IsScalar() && (EndsWith(node.Scalar(), ".yaml") || EndsWith(node.Scalar(), ".yml")) &&
        fs::path(node.Scalar()).is_relative() && !PathExists(node.Scalar()))
      node = YAML::Node((plan.ctx.data_root / node.Scalar()).string());
    const std::string key = FlowText(node);
    if (!plan.datasets.count(key) && !plan.missing.count(BaseName(c.descriptor) + "#" + key)) {
      try {
        plan.datasets.emplace(key, LoadDataset(node, plan.ctx));
        TakeWarnings();
      } catch (const Error& err) {
        plan.missing[BaseName(c.descriptor) + "#" + key].push_back(err.what());
      }
    }
    const auto it = plan.datasets.find(key);
    if (it != plan.datasets.end()) {
      const Dataset& ds = it->second;
      std::vector<std::string> absent;
      try {
        const CacheFiles& f = ds.Caches(c.config.backbone);
        std::vector<fs::path> need = {f.db_features, f.q_features};
        if (c.config.regions.ReadsMasks()) need.insert(need.end(), {f.db_masks, f.q_masks});
        const CellArtefacts in = CellArtefactDirs(ds, c.config, plan.ctx, plan.work_dir);
        for (const fs::path* p : {&in.vocabulary, &in.pca_model, &in.precomputed})
          if (!p->empty()) need.push_back(*p);
        for (const auto& p : need)
          if (!PathExists(p)) absent.push_back(p.string());
      } catch (const Error& err) {
        absent.push_back(err.what());
      }
      if (!absent.empty()) {
        auto& m = plan.missing[ds.name];
        for (const auto& a : absent)
          if (std::find(m.begin(), m.end(), a) == m.end()) m.push_back(a);
      } else {
        pc.dataset_key = key;
        pc.run_id = RunIdentity(ds, c.config, plan.ctx);
        pc.dirs = CellArtefactDirs(ds, c.config, plan.ctx, plan.work_dir);
        pc.images = static_cast<int64_t>(ds.db_images.size() + ds.q_images.size());
        pc.descriptors = HasParts(pc.dirs.descriptors, "db") && HasParts(pc.dirs.descriptors, "q") ? "cached"
                         : HasParts(pc.dirs.descriptors, "db")                                      ? "partial"
                                                                                                    : "none";
        pc.pca = !c.config.pca.enabled ? "off" : !pc.dirs.pca_model.empty() ? "file"
                 : PathExists(pc.dirs.pca / "pca.pkl.seal")                     ? "cached" : "none";
        pc.done = !o.force && ReadSealedResult(pc.result_file, pc.run_id).has_value();
      }
    }
    pc.cell = std::move(c);
    plan.cells.push_back(std::move(pc));
  }
  // Rename missing keys to dataset names for the report.
  std::map<std::string, std::vector<std::string>> missing;
  for (auto& [k, v] : plan.missing) {
    const std::string name = k.substr(0, k.find('#'));
    for (auto& x : v) missing[name].push_back(x);
  }
  plan.missing = std::move(missing);

  // Groups: cells connected by a shared descriptor or PCA folder.
  std::vector<int> parent(plan.cells.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int i) { return parent[i] == i ? i : parent[i] = find(parent[i]); };
  std::map<std::string, int> owner;
  for (size_t i = 0; i < plan.cells.size(); ++i) {
    if (plan.cells[i].dataset_key.empty()) continue;
    for (const fs::path* d : {&plan.cells[i].dirs.descriptors, &plan.cells[i].dirs.pca}) {
      const auto [it, fresh] = owner.emplace(d->string(), static_cast<int>(i));
      if (!fresh) parent[find(static_cast<int>(i))] = find(it->second);
    }
  }
  std::map<int, int> group_ids;
  for (size_t i = 0; i < plan.cells.size(); ++i)
    if (!plan.cells[i].dataset_key.empty())
      plan.cells[i].group = group_ids.emplace(find(static_cast<int>(i)), static_cast<int>(group_ids.size())).first->second;
  return plan;
}

std::string ExperimentPlan::Describe() const {
  std::string out = fmt::format("experiment {} ({}): {} cells, {} to compute, {} not available in this build, results in {}{}\n\n",
                                experiment->name, experiment->file.string(), cells.size(), todo(), unavailable.size(), out_dir.string(),
                                stand_in ? " [STAND-IN worlds]" : "");
  out += "| # | label | dataset | result | descriptors | PCA | group | configuration |\n|---:|---|---|---|---|---|---:|---|\n";
  for (size_t i = 0; i < cells.size(); ++i) {
    const auto& c = cells[i];
    out += fmt::format("| {} | {} | {} | {} | {} | {} | {} | `{}` |\n", i, c.cell.label, c.cell.dataset->name,
                       c.dataset_key.empty() ? "no data" : c.done ? "done" : "to compute", c.descriptors, c.pca,
                       c.group < 0 ? std::string("-") : std::to_string(c.group), c.cell.canonical);
  }
  if (!unavailable.empty()) {
    out += "\nNot available in this build (left out):\n";
    for (const auto& u : unavailable) out += fmt::format("- {} [{}]: {}\n", u.label, u.dataset, u.reason);
  }
  if (!experiment->limitations.empty()) {
    out += "\nLimitations:\n";
    for (const auto& l : experiment->limitations) out += "- " + l + "\n";
  }
  if (!missing.empty()) {
    out += "\nMissing data (data root " + ctx.data_root.string() + "):\n";
    for (const auto& [name, files] : missing) {
      out += "- " + name + ":\n";
      for (const auto& f : files) out += "    " + f + "\n";
    }
  }
  return out;
}

namespace {

// One cell, in this process: the pipeline, then the result with the experiment's fields, written atomically.
nlohmann::ordered_json RunCell(const ExperimentPlan& plan, const PlannedCell& pc, int threads, bool fresh,
                               int64_t max_memory) {
  const Dataset& ds = plan.datasets.at(pc.dataset_key);
  const ExperimentCell& c = pc.cell;
  RunOptions ro;
  ro.work_dir = plan.work_dir;
  ro.threads = threads;
  ro.fresh = fresh;
  ro.keep_descriptors = false;
  ro.max_memory = max_memory;
  TakeWarnings();
  RunOutput out = RunPipeline(ds, c.config, plan.ctx, ro);
  nlohmann::ordered_json j;
  j["label"] = c.label;
  j["experiment"] = plan.experiment->name;
  j["method"] = c.method;
  j["stand_in"] = plan.stand_in;
  nlohmann::ordered_json axes = nlohmann::ordered_json::object();
  for (const auto& [k, v] : c.axes) axes[k] = v;
  j["axes"] = axes;
  j["cell"] = {{"row", c.row}, {"group", c.group}, {"section", c.section}, {"dataset", c.dataset->label}};
  if (!plan.paper_table.empty())
    j["paper"] = {{"table", plan.paper_table}, {"method", c.method_paper}, {"dataset", c.dataset->paper},
                  {"setting", c.paper_setting}};
  for (auto& [k, v] : out.result.items()) j[k] = v;
  // Paper table 1's columns: segments per image and the resolution.
  const auto per = [](int64_t segments, size_t images) { return images ? static_cast<double>(segments) / images : 0.0; };
  j["avg_segments"] = {{"database", per(out.db.segments(), ds.db_images.size())},
                       {"query", per(out.q.segments(), ds.q_images.size())}};
  j["resolution"] = fmt::format("{}x{}", ds.image_height, ds.image_width);
  WriteSealedResult(pc.result_file, j);
  LogInfo("{} [{}]: {}", c.label, c.dataset->name, FormatRecallLine(j));
  return j;
}

class CellProgress {
 public:
  CellProgress(size_t total, int64_t images) : total_(total), images_total_(images), tty_(isatty(2)) {}
  void Done(int64_t images) {
    ++done_;
    images_ += images;
    if (!tty_) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const double rate = s > 0 ? images_ / s : 0;
    const double left = rate > 0 ? (images_total_ - images_) / rate : 0;
    fmt::print(stderr, "\r[{}/{} cells] {:.0f} images/s, about {:.0f} s left   {}", done_, total_, rate, left,
               done_ == total_ ? "\n" : "");
  }

 private:
  size_t total_, done_ = 0;
  int64_t images_total_, images_ = 0;
  bool tty_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace

ExperimentRunSummary RunExperiment(const ExperimentPlan& plan, const ExperimentRunOptions& o,
                                   const std::vector<size_t>& subset_in) {
  std::vector<size_t> subset = subset_in;
  if (subset.empty()) {
    subset.resize(plan.cells.size());
    std::iota(subset.begin(), subset.end(), 0);
  }
  std::map<std::string, std::vector<std::string>> missing;
  for (size_t i : subset) {
    VPR_CHECK(i < plan.cells.size(), "cell index {} out of range ({} cells)", i, plan.cells.size());
    if (plan.cells[i].dataset_key.empty()) missing[plan.cells[i].cell.dataset->name] = plan.missing.count(plan.cells[i].cell.dataset->name) ? plan.missing.at(plan.cells[i].cell.dataset->name) : std::vector<std::string>{};
  }
  if (!missing.empty()) {
    std::string msg = fmt::format("experiment {}: the data of {} dataset(s) is missing under {} (or use --stand-in):",
                                  plan.experiment->name, missing.size(), plan.ctx.data_root.string());
    for (const auto& [name, files] : missing) {
      msg += "\n  " + name + ":";
      for (const auto& f : files) msg += "\n    " + f;
    }
    ThrowInput("{}", msg);
  }
  // Groups in order of their first cell; within a group, cell order.
  std::vector<std::vector<size_t>> groups;
  std::map<int, size_t> gi;
  int64_t images = 0;
  size_t todo = 0;
  for (size_t i : subset) {
    const auto& c = plan.cells[i];
    if (c.done && !o.force) continue;
    const auto [it, fresh] = gi.emplace(c.group, groups.size());
    if (fresh) groups.emplace_back();
    groups[it->second].push_back(i);
    images += c.images;
    ++todo;
  }
  if (o.max_memory > 0)  // every cell to compute fits, or none starts
    for (const auto& g : groups)
      for (size_t i : g) {
        const PlannedCell& c = plan.cells[i];
        RunOptions ro;
        ro.work_dir = plan.work_dir;
        ro.threads = std::max(1, plan.threads / std::max(1, std::min<int>(o.jobs, static_cast<int>(groups.size()))));
        CheckMemoryLimit(EstimateRunMemory(plan.datasets.at(c.dataset_key), c.cell.config, plan.ctx, ro), o.max_memory,
                         fmt::format("cell '{}' [{}] of experiment {}", c.cell.label, c.cell.dataset->name, plan.experiment->name));
      }
  CellProgress progress(todo, images);
  const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(groups.size())));
  const int threads = std::max(1, plan.threads / jobs);
  ExperimentRunSummary summary;
  if (jobs <= 1) {
    for (const auto& g : groups)
      for (size_t k = 0; k < g.size(); ++k) {
        RunCell(plan, plan.cells[g[k]], threads, o.force && k == 0, o.max_memory);
        progress.Done(plan.cells[g[k]].images);
      }
  } else {
    // One forked worker per group (isolated warnings, logs and memory); each reports finished cells on a pipe
    // and dies with the parent (a killed run leaves no worker behind).
    int fds[2];
    if (pipe(fds) != 0) Throw("runner: pipe() failed");
    std::fflush(nullptr);
    size_t next = 0;
    std::set<pid_t> running;
    std::string failures;
    auto launch = [&](size_t g) {
      const pid_t pid = fork();
      if (pid < 0) Throw("runner: fork() failed");
      if (pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        close(fds[0]);
        Progress::SetEnabled(false);
        int code = 0;
        try {
          for (size_t k = 0; k < groups[g].size(); ++k) {
            RunCell(plan, plan.cells[groups[g][k]], threads, o.force && k == 0, o.max_memory);
            const std::string line = fmt::format("{}\n", groups[g][k]);
            if (write(fds[1], line.data(), line.size()) < 0) code = 3;
          }
        } catch (const std::exception& e) {
          std::fprintf(stderr, "error: %s\n", e.what());
          code = 2;
        }
        std::fflush(nullptr);
        _exit(code);
      }
      running.insert(pid);
    };
    // The parent keeps the write end open until every worker is launched, so no worker writes to a pipe
    // without a reader; progress lines are read as they come.
    std::string buf;
    auto drain = [&](int timeout_ms) {
      pollfd p{fds[0], POLLIN, 0};
      while (poll(&p, 1, timeout_ms) > 0) {
        char tmp[256];
        const ssize_t n = read(fds[0], tmp, sizeof(tmp));
        if (n <= 0) break;
        buf.append(tmp, static_cast<size_t>(n));
        for (size_t nl; (nl = buf.find('\n')) != std::string::npos; buf.erase(0, nl + 1))
          progress.Done(plan.cells[std::stoul(buf.substr(0, nl))].images);
        timeout_ms = 0;
      }
    };
    while (next < groups.size() && static_cast<int>(running.size()) < jobs) launch(next++);
    while (!running.empty()) {
      drain(200);
      int status = 0;
      for (pid_t pid; (pid = waitpid(-1, &status, WNOHANG)) > 0;) {
        running.erase(pid);
        if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) failures += fmt::format(" worker {} failed;", pid);
      }
      while (next < groups.size() && static_cast<int>(running.size()) < jobs) launch(next++);
    }
    drain(0);
    close(fds[1]);
    close(fds[0]);
    if (!failures.empty()) Throw("experiment {}:{} see the errors above", plan.experiment->name, failures);
  }
  for (size_t i : subset) {
    const auto& c = plan.cells[i];
    summary.results.push_back(nlohmann::ordered_json::parse(ReadFile(c.result_file)));
    (c.done && !o.force ? summary.reused : summary.computed)++;
  }
  return summary;
}

}  // namespace vpr
