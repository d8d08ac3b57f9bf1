#include "report/plot.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <map>

#include "util/error.h"
#include "util/strings.h"

namespace vpr::report {

namespace {

// Strings inside gnuplot double quotes: backslash escapes are interpreted, so \ and " are escaped.
std::string GpString(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\\' || c == '"') out += '\\';
    if (c == '\n' || c == '\r') c = ' ';
    out += c;
  }
  return out + "\"";
}

// Labels inside the data file: double-quoted, and gnuplot's data reader has no escape for '"'.
std::string DataLabel(std::string_view s) {
  std::string out = "\"";
  for (char c : s) out += (c == '"' ? '\'' : (c == '\n' || c == '\r' || c == '\t') ? ' ' : c);
  return out + "\"";
}

struct StorageUnit {
  const char* name;
  double bytes;
};

StorageUnit PickStorageUnit(double max_bytes) {
  if (max_bytes >= 1073741824.0) return {"GiB", 1073741824.0};
  if (max_bytes >= 1048576.0) return {"MiB", 1048576.0};
  if (max_bytes >= 1024.0) return {"KiB", 1024.0};
  return {"B", 1.0};
}

struct RawPoint {
  double x;  // bytes or ms
  double y;  // percent
  std::string label, series;
};

}  // namespace

void PlotSpec::Check() const {
  if (recall_k < 1) ThrowConfig("plot: recall K {} must be >= 1", recall_k);
  if (width < 100 || height < 100 || width > 10000 || height > 10000)
    ThrowConfig("plot: size {}x{} outside 100..10000 pixels", width, height);
  if (paper && paper_dataset.empty()) ThrowConfig("plot: paper points need a dataset name (paper_dataset)");
}

std::string PlotSpec::Stem() const {
  if (!name.empty()) return name;
  return fmt::format("{}_vs_r{}", x == Axis::kStorage ? "storage" : "time", recall_k);
}

PlotData BuildPlotData(const std::vector<LoadedResult>& results, const PlotSpec& spec) {
  spec.Check();
  const bool storage = spec.x == PlotSpec::Axis::kStorage;
  const std::string k = std::to_string(spec.recall_k);
  const std::vector<std::string> labels = ResultLabels(results);
  std::vector<RawPoint> raw;
  for (size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    const Json* y = FindPath(r.json, "recall." + k);
    if (!y || !y->is_number()) ThrowInput("{}: plot needs recall.{} (R@{}), which the result lacks", r.Where(), k, k);
    const char* xfield = storage ? "storage_bytes" : "retrieval_ms_per_query";
    const Json* x = FindPath(r.json, xfield);
    if (!x || !x->is_number()) ThrowInput("{}: plot needs the number '{}', which the result lacks", r.Where(), xfield);
    raw.push_back({x->get<double>(), 100.0 * y->get<double>(), FieldText(r, spec.labels, labels[i]),
                   spec.series.empty() ? "vprbench" : FieldText(r, spec.series, labels[i])});
  }
  if (spec.paper) {
    // Rows (method, setting) of the paper for the dataset that have both R@K and the x metric.
    const PaperReference& p = *spec.paper;
    const std::string xm = storage ? "Storage" : "Time";
    std::vector<std::pair<std::string, std::string>> rows;
    for (const auto& e : p.entries)
      if (std::find(rows.begin(), rows.end(), std::make_pair(e.method, e.setting)) == rows.end())
        rows.emplace_back(e.method, e.setting);
    for (const auto& [m, s] : rows) {
      const PaperEntry* ye = p.Find(m, spec.paper_dataset, "R@" + k, s);
      const PaperEntry* xe = p.Find(m, spec.paper_dataset, xm, s);
      if (!ye || !xe || !ye->value || !xe->value) continue;
      const PaperMetric* xmetric = p.Metric(xe->metric);
      // Storage in bytes, time in ms, as for our points.
      const double xv = storage ? PaperToCanonical(*xmetric, *xe->value) : 1000.0 * PaperToCanonical(*xmetric, *xe->value);
      raw.push_back({xv, *ye->value, s.empty() ? m : s, "paper: " + m});
    }
  }
  PlotData d;
  double xmax = 0;
  for (const auto& p : raw) xmax = std::max(xmax, p.x);
  const StorageUnit unit = storage ? PickStorageUnit(xmax) : StorageUnit{"ms", 1.0};
  d.x_unit = unit.name;
  d.x_label = storage ? fmt::format("Storage ({})", unit.name) : "Retrieval time per query (ms)";
  d.y_label = fmt::format("Recall@{} (%)", spec.recall_k);
  std::map<std::string, size_t> index;
  for (const auto& p : raw) {
    if (spec.log_x && !(p.x > 0)) {
      d.warnings.push_back(fmt::format("plot: point '{}' has x = {} and cannot sit on a log axis; left out", p.label, p.x));
      continue;
    }
    auto it = index.find(p.series);
    if (it == index.end()) {
      it = index.emplace(p.series, d.series.size()).first;
      d.series.push_back({p.series, {}});
    }
    d.series[it->second].points.push_back({p.x / unit.bytes, p.y, p.label});
  }
  if (d.series.empty()) ThrowConfig("plot {}: no points to draw", spec.Stem());
  for (auto& s : d.series)
    std::stable_sort(s.points.begin(), s.points.end(), [](const PlotPoint& a, const PlotPoint& b) { return a.x < b.x; });
  return d;
}

std::string GnuplotData(const PlotData& d) {
  std::string out = fmt::format("# vprbench report plot data: x = {}, y = {}\n# columns: x y label\n", d.x_label, d.y_label);
  for (size_t s = 0; s < d.series.size(); ++s) {
    if (s > 0) out += "\n\n";  // two blank lines end a gnuplot data block (plot ... index s)
    out += fmt::format("# series {}: {}\n", s, d.series[s].title);
    for (const auto& p : d.series[s].points) out += fmt::format("{:.6g} {:.6g} {}\n", p.x, p.y, DataLabel(p.label));
  }
  return out;
}

std::string GnuplotScript(const PlotData& d, const PlotSpec& spec, const std::string& data_file) {
  const std::string stem = spec.Stem();
  std::string s;
  s += fmt::format("# Written by vprbench report. Draw with: gnuplot {}.gp  (in this folder)\n", stem);
  s += "set encoding utf8\n";
  if (!spec.title.empty()) s += "set title " + GpString(spec.title) + "\n";
  s += "set xlabel " + GpString(d.x_label) + "\n";
  s += "set ylabel " + GpString(d.y_label) + "\n";
  s += "set grid\nset key bottom right\n";
  s += "set offsets graph 0.05, graph 0.05, graph 0.08, graph 0.05\n";
  if (spec.log_x) s += "set logscale x\n";
  // Terminals without enhanced text mode: labels such as vlad_hard|order=3 print literally.
  s += fmt::format("if (strstrt(GPVAL_TERMINALS, \"pngcairo\") > 0) {{ set terminal pngcairo noenhanced size {},{} }} "
                   "else {{ set terminal png noenhanced size {},{} }}\n",
                   spec.width, spec.height, spec.width, spec.height);
  s += "set output " + GpString(stem + ".png") + "\n";
  std::vector<std::string> plots;
  for (size_t i = 0; i < d.series.size(); ++i) {
    plots.push_back(fmt::format("{} index {} using 1:2 with linespoints pt 7 ps 1.2 title {}", GpString(data_file), i,
                                GpString(d.series[i].title)));
    // Labels above the points of even series and below those of odd ones, so that two curves through the
    // same points (ours and the paper's) keep their labels apart.
    plots.push_back(fmt::format("{} index {} using 1:2:3 with labels offset char 0,{} font \",8\" notitle",
                                GpString(data_file), i, i % 2 == 0 ? 1 : -1));
  }
  s += "plot " + Join(plots, ", \\\n     ") + "\n";
  s += fmt::format("set terminal svg noenhanced size {},{}\n", spec.width, spec.height);
  s += "set output " + GpString(stem + ".svg") + "\n";
  s += "replot\nunset output\n";
  return s;
}

std::optional<fs::path> FindOnPath(const std::string& program) {
  if (program.find('/') != std::string::npos) {
    if (::access(program.c_str(), X_OK) == 0) return fs::path(program);
    return std::nullopt;
  }
  const char* path = std::getenv("PATH");
  if (!path) return std::nullopt;
  for (const auto& dir : Split(path, ':')) {
    const fs::path p = fs::path(dir.empty() ? "." : dir) / program;
    std::error_code ec;
    if (fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0) return p;
  }
  return std::nullopt;
}

ProcessResult RunProcess(const std::vector<std::string>& argv, const fs::path& workdir, int timeout_s) {
  VPR_CHECK(!argv.empty(), "RunProcess: empty argv");
  ProcessResult res;
  int fds[2];
  if (::pipe(fds) != 0) Throw("cannot create a pipe to run {}", argv[0]);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    Throw("cannot fork to run {}", argv[0]);
  }
  if (pid == 0) {
    // Child: own process group (so a timeout kills everything it started), stdin closed, output to the pipe.
    ::setpgid(0, 0);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, 0);
    ::dup2(fds[1], 1);
    ::dup2(fds[1], 2);
    ::close(fds[0]);
    ::close(fds[1]);
    if (!workdir.empty() && ::chdir(workdir.c_str()) != 0) ::_exit(126);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also from the parent, so the group exists before any kill below
  ::close(fds[1]);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
  char buf[4096];
  bool open = true;
  while (open) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      res.timed_out = true;
      ::kill(-pid, SIGKILL);
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 200)));
    if (r < 0 && errno != EINTR) break;
    if (r > 0) {
      const ssize_t got = ::read(fds[0], buf, sizeof(buf));
      if (got > 0) res.output.append(buf, static_cast<size_t>(got));
      else if (got == 0 || errno != EINTR) open = false;
    }
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!res.timed_out && WIFEXITED(status)) res.exit_code = WEXITSTATUS(status);
  return res;
}

PlotOutcome WritePlot(const std::vector<LoadedResult>& results, const PlotSpec& spec, const fs::path& dir, bool run) {
  const PlotData data = BuildPlotData(results, spec);
  const std::string stem = spec.Stem();
  EnsureDir(dir);
  PlotOutcome o;
  o.script = dir / (stem + ".gp");
  o.data = dir / (stem + ".dat");
  o.png = dir / (stem + ".png");
  o.svg = dir / (stem + ".svg");
  WriteFileAtomic(o.data, GnuplotData(data));
  WriteFileAtomic(o.script, GnuplotScript(data, spec, o.data.filename().string()));
  std::vector<std::string> notes = data.warnings;
  const std::string by_hand = fmt::format("to draw it: cd {} && gnuplot {}", dir.string(), o.script.filename().string());
  const std::optional<fs::path> gnuplot = run ? FindOnPath("gnuplot") : std::nullopt;
  if (!run) {
    notes.push_back(fmt::format("wrote {} and {}; {}", o.script.string(), o.data.string(), by_hand));
  } else if (!gnuplot) {
    notes.push_back(fmt::format("gnuplot is not on PATH (Debian: apt-get install gnuplot-nox); wrote {} and {}; {}",
                                o.script.string(), o.data.string(), by_hand));
  } else {
    // Stale images of an earlier report must not pass for this one's.
    std::error_code ec;
    fs::remove(o.png, ec);
    fs::remove(o.svg, ec);
    const ProcessResult pr = RunProcess({gnuplot->string(), o.script.filename().string()}, dir, 120);
    const bool images = fs::is_regular_file(o.png, ec) && fs::file_size(o.png, ec) > 0 &&
                        fs::is_regular_file(o.svg, ec) && fs::file_size(o.svg, ec) > 0;
    o.ran = pr.exit_code == 0 && images;
    if (o.ran) {
      notes.push_back(fmt::format("wrote {} and {}", o.png.string(), o.svg.string()));
      if (!Trim(pr.output).empty()) notes.push_back("gnuplot said: " + Trim(pr.output));
    } else {
      notes.push_back(fmt::format("gnuplot {} {}: {}; the script and data are in {}; {}", o.script.filename().string(),
                                  pr.timed_out ? "timed out" : fmt::format("exited with {}", pr.exit_code),
                                  Trim(pr.output), dir.string(), by_hand));
    }
  }
  o.message = Join(notes, "\n");
  return o;
}

}  // namespace vpr::report
