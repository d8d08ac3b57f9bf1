#include "slurm/submit.h"

#include <unistd.h>

#include <cstdio>

#include "experiment/runner.h"
#include "util/error.h"
#include "util/log.h"
#include "util/strings.h"

namespace vpr::slurm {

std::string ShellQuote(const std::string& w) {
  if (!w.empty() && w.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=./:,@%") ==
                        std::string::npos)
    return w;
  std::string q = "'";
  for (char c : w) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

namespace {

std::string Abs(const std::string& p) { return p.empty() ? p : fs::absolute(p).lexically_normal().string(); }

std::string ThisProgram() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("vprbench") : p.string();
}

// The `vprbench run` words every job repeats: the same run file and flags, with absolute paths (jobs may start
// in another folder).
std::vector<std::string> RunWords(const RunFileOptions& r, const fs::path& out_dir, const std::string& program) {
  std::vector<std::string> w = {program, "run", Abs(r.config), "--out", out_dir.string()};
  auto add = [&](const char* flag, const std::string& v) {
    if (!v.empty()) {
      w.push_back(flag);
      w.push_back(Abs(v));
    }
  };
  add("--data-root", r.data_root);
  add("--vocab-root", r.vocab_root);
  add("--datasets-dir", r.datasets_dir);
  add("--work-dir", r.work_dir);
  for (const auto& s : r.overrides) {
    w.push_back("--set");
    w.push_back(s);
  }
  for (const auto& s : r.only) {
    w.push_back("--only");
    w.push_back(s);
  }
  if (r.max_memory > 0) w.insert(w.end(), {"--max-memory", std::to_string(r.max_memory)});  // bytes
  if (r.part_bytes > 0) w.insert(w.end(), {"--part-bytes", std::to_string(r.part_bytes)});
  return w;
}

std::string Quoted(const std::vector<std::string>& words) {
  std::vector<std::string> q;
  for (const auto& w : words) q.push_back(ShellQuote(w));
  return Join(q, " ");
}

std::string Header(const SlurmOptions& o, const std::string& job_name, const std::string& output) {
  std::string h = "#SBATCH --job-name=" + ShellQuote(job_name) + "\n#SBATCH --output=" + ShellQuote(output) + "\n";
  if (!o.partition.empty()) h += "#SBATCH --partition=" + ShellQuote(o.partition) + "\n";
  if (!o.time.empty()) h += "#SBATCH --time=" + ShellQuote(o.time) + "\n";
  if (o.cpus > 0) h += fmt::format("#SBATCH --cpus-per-task={}\n", o.cpus);
  if (!o.mem.empty()) h += "#SBATCH --mem=" + ShellQuote(o.mem) + "\n";
  for (const auto& a : o.sbatch_args) h += "#SBATCH " + a + "\n";
  return h;
}

std::string Capture(const std::string& cmd, int* rc) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) Throw("cannot run '{}'", cmd);
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) out.append(buf, n);
  const int status = ::pclose(p);
  *rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  return out;
}

// `sbatch --parsable` prints "JOBID" or "JOBID;CLUSTER".
std::string SubmitOne(const std::string& cmd) {
  int rc = 0;
  const std::string out = Capture(cmd, &rc);
  std::string id = Trim(out.substr(0, out.find(';')));
  if (rc != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    Throw("'{}' failed (exit code {}): {}", cmd, rc, Trim(out));
  return id;
}

}  // namespace

std::string Submission::ShardCommand(const SlurmOptions& o) const {
  return ShellQuote(o.sbatch) + " --parsable " + ShellQuote(shard_path().string());
}

std::string Submission::MergeCommand(const SlurmOptions& o, const std::string& array_job) const {
  std::string c = ShellQuote(o.sbatch) + " --parsable";
  if (!array_job.empty())
    c += " --dependency=afterany:" + array_job + " --export=ALL,VPRBENCH_ARRAY_JOB=" + array_job;
  return c + " " + ShellQuote(merge_path().string());
}

Submission Prepare(const RunFileOptions& run, const SlurmOptions& o) {
  if (run.force) ThrowConfig("submit --force: remove the output folder's results and work/ instead (pieces share them)");
  if (o.array_size < 0) ThrowConfig("submit --array-size {}: must be at least 1", o.array_size);
  if (o.cpus < 0) ThrowConfig("submit --cpus {}: must be at least 1", o.cpus);
  Submission s;
  const bool experiment = IsExperimentFile(run.config);
  if (experiment) {
    ExperimentRunOptions e;
    e.data_root = run.data_root, e.vocab_root = run.vocab_root, e.datasets_dir = run.datasets_dir, e.out = run.out;
    e.work_dir = run.work_dir, e.overrides = run.overrides, e.only = run.only, e.stand_in = o.stand_in;
    e.stand_in_dir = o.stand_in_dir;
    const ExperimentPlan plan = PlanExperiment(run.config, e);
    s.name = plan.experiment->name;
    s.out_dir = fs::absolute(plan.out_dir).lexically_normal();
    s.cells = static_cast<int>(plan.cells.size());
    for (const auto& c : plan.cells) s.cells_current += c.done ? 1 : 0;
  } else {
    const RunPlan plan = PlanRunFile(run);
    s.name = plan.name;
    s.out_dir = fs::absolute(plan.out_dir).lexically_normal();
    s.cells = static_cast<int>(plan.cells.size());
    for (const auto& c : plan.cells)
      if (CurrentResult(plan, c)) ++s.cells_current;
  }
  s.dir = s.out_dir / "slurm";
  const int missing = s.cells - s.cells_current;
  s.pieces = missing == 0 ? 0 : (o.array_size > 0 ? o.array_size : missing);

  const std::string program = o.program.empty() ? ThisProgram() : Abs(o.program);
  std::vector<std::string> words = RunWords(run, s.out_dir, program);
  if (o.stand_in) words.push_back("--stand-in");
  if (!o.stand_in_dir.empty()) {
    words.push_back("--stand-in-dir");
    words.push_back(Abs(o.stand_in_dir));
  }
  // An experiment's run writes its own report (<out>/report); a run file's is written by `vprbench report`.
  const std::string report =
      experiment ? std::string("# (the experiment's run wrote its report to ") + (s.out_dir / "report").string() + ")\n"
                 : ShellQuote(program) + " report " + ShellQuote(s.out_dir.string()) + " --out " +
                       ShellQuote((s.out_dir / "report").string()) + "\n";
  // Threads follow the CPUs Slurm gives each task (without --cpus, one), unless --threads was given.
  const std::string threads =
      run.threads > 0 ? std::to_string(run.threads) : std::string("\"${SLURM_CPUS_PER_TASK:-1}\"");
  const std::string job = o.job_name.empty() ? "vprbench-" + s.name : o.job_name;
  const std::string cwd = ShellQuote(fs::current_path().string());
  const std::string status = ShellQuote((s.dir / "status").string());
  const std::string logs = (s.dir / "logs").string();

  s.shard_script = fmt::format(
      "#!/bin/bash\n"
      "# Piece $SLURM_ARRAY_TASK_ID of {n} of the run file {cfg} (vprbench run --shard I/{n}); written by "
      "vprbench submit.\n"
      "{hdr}#SBATCH --array=1-{n}\n"
      "cd {cwd} || exit 1\n"
      "{run} --threads {threads} --shard \"$SLURM_ARRAY_TASK_ID/{n}\"\n"
      "rc=$?\n"
      "# The merge job reads these: a missing file is a piece that was killed, timed out or cancelled.\n"
      "mkdir -p {status}\n"
      "echo \"$rc\" > {status}/shard-$SLURM_ARRAY_TASK_ID.rc.tmp && mv -f {status}/shard-$SLURM_ARRAY_TASK_ID.rc.tmp "
      "{status}/shard-$SLURM_ARRAY_TASK_ID.rc\n"
      "exit \"$rc\"\n",
      fmt::arg("n", s.pieces), fmt::arg("cfg", ShellQuote(Abs(run.config))),
      fmt::arg("hdr", Header(o, job, logs + "/shard-%A_%a.out")), fmt::arg("cwd", cwd), fmt::arg("run", Quoted(words)),
      fmt::arg("threads", threads), fmt::arg("status", status));

  s.merge_script = fmt::format(
      "#!/bin/bash\n"
      "# Merge of the {n} pieces of {cfg}: runs after the whole array (afterany), lists the pieces that did not\n"
      "# succeed with their logs, else writes the results table and the report; written by vprbench submit.\n"
      "{hdr}"
      "cd {cwd} || exit 1\n"
      "failed=0\n"
      "for i in $(seq 1 {n}); do\n"
      "  log={logs}/shard-${{VPRBENCH_ARRAY_JOB:-ARRAY}}_$i.out\n"
      "  if [ ! -s {status}/shard-$i.rc ]; then\n"
      "    echo \"piece $i/{n} did not finish (killed, timed out or cancelled); log: $log\"; failed=1\n"
      "  elif [ \"$(cat {status}/shard-$i.rc)\" != 0 ]; then\n"
      "    echo \"piece $i/{n} failed with exit code $(cat {status}/shard-$i.rc); log: $log\"; failed=1\n"
      "  else continue; fi\n"
      "  [ -f \"$log\" ] && tail -n 20 \"$log\" | sed 's/^/    /'\n"
      "done\n"
      "if [ \"$failed\" != 0 ]; then\n"
      "  echo \"not merging: submitting the same command again redoes only what is missing\"; exit 1\n"
      "fi\n"
      "{run} --threads {threads} || exit $?\n"
      "{report}",
      fmt::arg("n", s.pieces), fmt::arg("cfg", ShellQuote(Abs(run.config))),
      fmt::arg("hdr", Header(o, job + "-merge", logs + "/merge-%j.out")), fmt::arg("cwd", cwd),
      fmt::arg("logs", ShellQuote(logs)), fmt::arg("status", status), fmt::arg("run", Quoted(words)),
      fmt::arg("threads", threads), fmt::arg("report", report));
  return s;
}

JobIds Submit(const Submission& s, const SlurmOptions& o) {
  EnsureDir(s.dir / "logs");
  EnsureDir(s.dir / "status");
  // An earlier submission's status would make the merge believe pieces of this one finished.
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(s.dir / "status", ec))
    if (StartsWith(e.path().filename().string(), "shard-")) fs::remove(e.path(), ec);
  JobIds ids;
  if (s.pieces > 0) {
    WriteFileAtomic(s.shard_path(), s.shard_script);
    ids.array = SubmitOne(s.ShardCommand(o));
  }
  WriteFileAtomic(s.merge_path(), s.merge_script);
  ids.merge = SubmitOne(s.MergeCommand(o, ids.array));
  return ids;
}

}  // namespace vpr::slurm
