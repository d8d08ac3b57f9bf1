#include "experiment/shard.h"

#include <algorithm>
#include <chrono>
#include <deque>
#include <map>
#include <set>
#include <thread>

#include "experiment/locks.h"
#include "experiment/seal.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/log.h"
#include "util/strings.h"

namespace vpr {

Shard ParseShard(const std::string& spec) {
  const size_t slash = spec.find('/');
  Shard s;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    size_t used = 0;
    s.index = std::stoi(spec.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("index");
    const std::string n = spec.substr(slash + 1);
    s.count = std::stoi(n, &used);
    if (used != n.size()) throw std::invalid_argument("count");
  } catch (const std::exception&) {
    ThrowConfig("--shard '{}': expected I/N, e.g. 2/4 (the second of four pieces)", spec);
  }
  if (s.count < 1 || s.index < 1 || s.index > s.count)
    ThrowConfig("--shard '{}': need 1 <= I <= N (pieces are numbered from 1)", spec);
  return s;
}

namespace {

using Clock = std::chrono::steady_clock;

enum class Kind { kPca, kRange, kCell };

struct Unit {
  Kind kind;
  size_t cell;     // the cell whose configuration computes it (the first one that needs it)
  int range = 0;   // kRange: 0-based range index
  CellArtefacts dirs;
  std::vector<fs::path> locks;
  std::vector<size_t> deps;
  int owner = 0;   // 0-based piece
  std::string name;
};

class ShardRunner {
 public:
  ShardRunner(const ShardWork& work, Shard shard) : work_(work), shard_(shard) {
    if (work.run_options.work_dir.empty()) ThrowConfig("--shard needs a work directory shared by the pieces");
    Build();
  }

  ShardReport Run() {
    std::deque<size_t> todo;
    std::set<size_t> queued;
    for (size_t u = 0; u < units_.size(); ++u)
      if (units_[u].owner == shard_.index - 1) {
        todo.push_back(u);
        queued.insert(u);
      }
    std::set<size_t> announced;  // units we said we wait for
    double poll = 0.1;
    while (!todo.empty()) {
      bool progressed = false;
      std::vector<size_t> adopt;  // dependencies nobody is computing: this piece does them first
      for (auto it = todo.begin(); it != todo.end();) {
        const size_t id = *it;
        const Unit& u = units_[id];
        if (Done(u)) {
          if (u.owner == shard_.index - 1 && !computed_.count(id)) ++report_.done_by_others;
          it = todo.erase(it);
          continue;
        }
        bool ready = true;
        for (size_t d : u.deps)
          if (!Done(units_[d])) {
            ready = false;
            if (!queued.count(d) && !AnyLocked(units_[d])) {
              adopt.push_back(d);
              queued.insert(d);
            }
          }
        if (!ready) {
          ++it;
          continue;
        }
        std::vector<FileLock> held;
        bool busy = false;
        for (const auto& l : u.locks) {
          auto lock = FileLock::TryAcquire(l);
          if (!lock) {
            busy = true;
            if (announced.insert(id).second)
              LogInfo("shard {}/{}: {} is being computed by another piece ({}); taking other work", shard_.index,
                      shard_.count, u.name, FileLock::Holder(l));
            break;
          }
          held.push_back(std::move(*lock));
        }
        if (busy) {
          ++it;
          continue;
        }
        if (!Done(u)) {  // checked again under the lock: another piece may have finished it meanwhile
          Compute(u);
          computed_.insert(id);
          ++report_.computed;
        }
        progressed = true;
        it = todo.erase(it);
      }
      // After this piece's own units: it helps rather than waits for an owner that is late or dead.
      for (size_t a : adopt) {
        LogInfo("shard {}/{}: {} is needed and not started; computing it here", shard_.index, shard_.count,
                units_[a].name);
        todo.push_back(a);
        progressed = true;
      }
      if (todo.empty() || progressed) {
        poll = 0.1;
        continue;
      }
      // Everything left waits for units locked by other pieces.
      const auto t0 = Clock::now();
      std::this_thread::sleep_for(std::chrono::duration<double>(poll));
      report_.waited_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
      poll = std::min(2.0, poll * 1.5);
    }
    return report_;
  }

 private:
  // Owners are assigned over all cells, done or not, so that every piece derives the same assignment whatever
  // the others finished before it started; units are made only for the cells still to compute.
  void Build() {
    const int n = shard_.count;
    std::vector<CellArtefacts> dirs;
    std::map<fs::path, int> pca_owner;
    for (const ShardCell& cell : work_.cells) {
      dirs.push_back(CellArtefactDirs(*cell.dataset, cell.config, work_.ctx, work_.run_options.work_dir));
      if (FitsPca(cell.config)) pca_owner.emplace(dirs.back().pca, static_cast<int>(pca_owner.size()) % n);
    }
    std::map<fs::path, size_t> pca_unit;
    std::map<fs::path, std::vector<size_t>> range_units;
    for (size_t c = 0; c < work_.cells.size(); ++c) {
      const ShardCell& cell = work_.cells[c];
      if (cell.current()) continue;
      const CellArtefacts& d = dirs[c];
      std::vector<size_t> deps;
      if (FitsPca(cell.config)) {
        auto [it, fresh] = pca_unit.emplace(d.pca, units_.size());
        if (fresh)
          units_.push_back({Kind::kPca, c, 0, d, {fs::path(d.pca.string() + ".lock")}, {}, pca_owner.at(d.pca),
                            fmt::format("the PCA fit of '{}'", cell.label)});
        deps.push_back(it->second);
      }
      auto [rit, fresh] = range_units.emplace(d.descriptors, std::vector<size_t>());
      if (fresh)
        for (int r = 0; r < n; ++r) {
          rit->second.push_back(units_.size());
          units_.push_back({Kind::kRange, c, r, d, {d.descriptors / fmt::format("range-{}-of-{}.lock", r + 1, n)}, deps,
                            r, fmt::format("descriptor range {}/{} of '{}'", r + 1, n, cell.label)});
        }
      deps.insert(deps.end(), rit->second.begin(), rit->second.end());
      // The search results are shared by the cells of one descriptor key: one search at a time.
      units_.push_back({Kind::kCell, c, 0, d,
                        {work_.run_options.work_dir / "locks" / (cell.lock_name + ".lock"), d.descriptors / "search.lock"},
                        deps, static_cast<int>(c % static_cast<size_t>(n)), fmt::format("cell '{}'", cell.label)});
    }
    report_.units = static_cast<int>(std::count_if(units_.begin(), units_.end(), [&](const Unit& u) { return !Done(u); }));
  }

  static bool FitsPca(const PipelineConfig& c) { return c.pca.enabled && c.pca.model.empty(); }  // SPEC 1.4

  bool AnyLocked(const Unit& u) const {
    return std::any_of(u.locks.begin(), u.locks.end(), [](const fs::path& l) { return FileLock::IsLocked(l); });
  }

  bool Done(const Unit& u) const {
    const Dataset& ds = *work_.cells[u.cell].dataset;
    switch (u.kind) {
      case Kind::kPca:
        return PathExists(u.dirs.pca / "pca.pkl.seal") && PathExists(u.dirs.pca / "pca.json");  // seal written last
      case Kind::kRange: {
        const auto ndb = static_cast<int64_t>(ds.db_images.size()), nq = static_cast<int64_t>(ds.q_images.size());
        const ImageRange d = ShardRange(ndb, u.range, shard_.count), q = ShardRange(nq, u.range, shard_.count);
        return DescriptorPartsCover(u.dirs.descriptors, "db", d.begin, d.end, ndb) &&
               DescriptorPartsCover(u.dirs.descriptors, "q", q.begin, q.end, nq);
      }
      case Kind::kCell:
        return work_.cells[u.cell].current();
    }
    return false;
  }

  void Compute(const Unit& u) {
    const ShardCell& cell = work_.cells[u.cell];
    const Dataset& ds = *cell.dataset;
    LogInfo("shard {}/{}: computing {}", shard_.index, shard_.count, u.name);
    RunOptions ro = work_.run_options;
    ro.output.clear();
    switch (u.kind) {
      case Kind::kPca:
        ro.until = RunOptions::Until::kPca;
        RunPipeline(ds, cell.config, work_.ctx, ro);
        break;
      case Kind::kRange:
        ro.until = RunOptions::Until::kDescriptors;
        ro.db_range = ShardRange(static_cast<int64_t>(ds.db_images.size()), u.range, shard_.count);
        ro.q_range = ShardRange(static_cast<int64_t>(ds.q_images.size()), u.range, shard_.count);
        RunPipeline(ds, cell.config, work_.ctx, ro);
        break;
      case Kind::kCell:
        cell.compute();
        break;
    }
  }

  const ShardWork& work_;
  Shard shard_;
  std::vector<Unit> units_;
  std::set<size_t> computed_;
  ShardReport report_;
};

}  // namespace

ShardReport RunShard(const ShardWork& work, Shard shard) {
  ShardRunner runner(work, shard);
  return runner.Run();
}

ShardWork RunFileShardWork(const RunPlan& plan) {
  if (plan.force) ThrowConfig("--shard with --force: pieces would delete each other's artefacts; remove the work directory instead");
  ShardWork w;
  w.ctx = plan.ctx;
  w.run_options = plan.run_options;
  for (const auto& c : plan.cells)
    w.cells.push_back({c.label, &plan.dataset, c.config, c.file.filename().string(),
                       [&plan, &c] { return CurrentResult(plan, c).has_value(); },
                       [&plan, &c] { ComputeCell(plan, c); }});
  return w;
}

ShardWork ExperimentShardWork(const ExperimentPlan& plan, const ExperimentRunOptions& o) {
  if (o.force) ThrowConfig("--shard with --force: pieces would delete each other's artefacts; remove the work directory instead");
  ShardWork w;
  w.ctx = plan.ctx;
  w.run_options.work_dir = plan.work_dir;
  w.run_options.threads = plan.threads;
  for (size_t i = 0; i < plan.cells.size(); ++i) {
    const PlannedCell& c = plan.cells[i];
    if (c.dataset_key.empty()) {
      RunExperiment(plan, o, {i});  // throws the list of missing files
      continue;
    }
    std::string lock = fs::relative(c.result_file, plan.out_dir).string();
    std::replace(lock.begin(), lock.end(), '/', '_');
    w.cells.push_back({c.cell.label, &plan.datasets.at(c.dataset_key), c.cell.config, lock,
                       [&c] { return ReadSealedResult(c.result_file, c.run_id).has_value(); },
                       [&plan, &o, i] { RunExperiment(plan, o, {i}); }});
  }
  return w;
}

}  // namespace vpr
