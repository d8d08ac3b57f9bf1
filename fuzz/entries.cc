#include "entries.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>

#include "datasets/dataset.h"
#include "datasets/matfile.h"
#include "experiment/experiment.h"
#include "experiment/run_file.h"
#include "io/caches.h"
#include "io/inspect.h"
#include "io/npy.h"
#include "io/pickle.h"
#include "io/sklearn_pca.h"
#include "io/torch_pt.h"
#include "io/zip.h"
#include "util/error.h"
#include "util/fs.h"

namespace vpr::fuzz {
namespace {

// A private folder for the inputs of file-based readers, removed at exit.
const fs::path& ScratchDir() {
  static const fs::path dir = [] {
    std::string tmpl = (fs::temp_directory_path() / "vprbench-fuzz-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) Throw("fuzz: cannot create a scratch folder under {}", fs::temp_directory_path().string());
    static const fs::path keep = tmpl;
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(keep, ec);
    });
    return keep;
  }();
  return dir;
}

// One input as a file, removed afterwards. Each gets a new name: the HDF5 check remembers files by path, size
// and modification time, and two inputs of one size can be written within the file system's clock tick.
class Input {
 public:
  Input(std::string_view bytes, const std::string& name) {
    static uint64_t counter = 0;
    path_ = ScratchDir() / (std::to_string(counter++) + "-" + name);
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) Throw("fuzz: cannot write {}", path_.string());
  }
  Input(const Input&) = delete;
  Input& operator=(const Input&) = delete;
  ~Input() {
    std::error_code ec;
    fs::remove(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Runs `f`; a named error is a valid answer to a hostile file.
template <typename F>
void Named(F&& f) {
  try {
    f();
  } catch (const Error&) {
  }
}

// Converts every array reached from `v` the ways callers do, without recursion (the value may be deep).
void Touch(const py::ValuePtr& root) {
  std::vector<const py::Value*> todo = {root.get()};
  size_t visited = 0;
  while (!todo.empty() && ++visited < 100000) {
    const py::Value* v = todo.back();
    todo.pop_back();
    if (!v) continue;
    if (v->kind == py::Kind::kNdArray) {
      Named([&] { v->array.CheckConsistent("fuzz"); });
      Named([&] { (void)v->array.ToDoubles("fuzz"); });
      Named([&] { (void)v->array.ToStrings("fuzz"); });
      for (const auto& o : v->array.objects) todo.push_back(o.get());
    }
    for (const auto& i : v->items) todo.push_back(i.get());
    for (const auto& [k, x] : v->dict) {
      todo.push_back(k.get());
      todo.push_back(x.get());
    }
    todo.push_back(v->object.args.get());
    todo.push_back(v->object.state.get());
  }
}

void TouchMat(const mat::Value& root) {
  std::vector<const mat::Value*> todo = {&root};
  while (!todo.empty()) {
    const mat::Value* v = todo.back();
    todo.pop_back();
    Named([&] { (void)v->Integers(); });
    Named([&] { (void)v->Strings(); });
    Named([&] { (void)v->String(); });
    for (const auto& c : v->cells) todo.push_back(&c);
    for (const auto& c : v->field_values) todo.push_back(&c);
  }
}

void Pickle(std::string_view bytes) {
  Named([&] {
    py::UnpickleOptions o;
    o.source = "fuzz.pkl";
    Touch(py::Unpickle(bytes, o));
  });
}

void Npy(std::string_view bytes) {
  Named([&] {
    const py::NdArray a = ParseNpy(bytes, "fuzz.npy");
    Named([&] { (void)a.ToDoubles("fuzz.npy"); });
    Named([&] { (void)a.ToStrings("fuzz.npy"); });
  });
}

void ZipTorch(std::string_view bytes) {
  Named([&] {
    const zip::Reader r{std::string(bytes), "fuzz.zip"};
    for (const auto& e : r.entries()) Named([&] { (void)r.Read(e); });
  });
  const Input input(bytes, "c_centers.pt");
  const fs::path& p = input.path();
  Named([&] { (void)LoadTorchTensor(p); });
}

void SklearnPcaReader(std::string_view bytes) {
  const Input input(bytes, "pca.pkl");
  const fs::path& p = input.path();
  Named([&] { (void)LoadSklearnPca(p); });
}

void Mat(std::string_view bytes) {
  const Input input(bytes, "fuzz.mat");
  const fs::path& p = input.path();
  Named([&] {
    const mat::File f(p);
    for (const auto& name : f.VariableNames()) Named([&] { TouchMat(f.Read(name)); });
  });
}

void Hdf5(std::string_view bytes) {
  const Input input(bytes, "fuzz.h5");
  const fs::path& p = input.path();
  InspectOptions o;
  o.full = true;
  Named([&] { (void)InspectFile(p, o); });
  Named([&] {
    const MaskCache masks(p);
    for (const auto& image : masks.ImageNames()) Named([&] { (void)masks.Read(image, true); });
  });
  Named([&] {
    const FeatureCache features(p);
    for (const auto& image : features.ImageNames()) Named([&] { (void)features.Read(image); });
  });
}

void DatasetYaml(std::string_view bytes) {
  const Input input(bytes, "dataset.yaml");
  const fs::path& p = input.path();
  Named([&] { (void)LoadDatasetFile(p, MakeDatasetContext(ScratchDir().string())); });
}

void RunYaml(std::string_view bytes) {
  const Input input(bytes, "run.yaml");
  const fs::path& p = input.path();
  Named([&] {
    RunFileOptions o;
    o.config = p.string();
    o.data_root = ScratchDir().string();
    o.out = (ScratchDir() / "out").string();
    (void)PlanRunFile(o);
  });
}

void ExperimentYaml(std::string_view bytes) {
  const Input input(bytes, "experiment.yaml");
  const fs::path& p = input.path();
  Named([&] { (void)ExpandExperiment(LoadExperiment(p)); });
}

}  // namespace

const std::vector<Target>& Targets() {
  static const std::vector<Target> targets = {
      {"pickle", ".pkl", Pickle},
      {"npy", ".npy", Npy},
      {"zip_torch", ".pt", ZipTorch},
      {"sklearn_pca", ".pkl", SklearnPcaReader},
      {"mat", ".mat", Mat},
      {"hdf5", ".h5", Hdf5},
      {"dataset_yaml", ".yaml", DatasetYaml},
      {"run_yaml", ".yaml", RunYaml},
      {"experiment_yaml", ".yaml", ExperimentYaml},
  };
  return targets;
}

const Target& FindTarget(std::string_view name) {
  for (const auto& t : Targets())
    if (t.name == name) return t;
  Throw("fuzz: no target '{}'", name);
}

}  // namespace vpr::fuzz
