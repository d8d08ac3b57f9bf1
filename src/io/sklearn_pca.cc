// Pickled scikit-learn PCA (SPEC section 1.4): an sklearn.decomposition.PCA object whose BUILD state is the
// estimator's __dict__. transform(x) = (x - mean_) @ components_.T, divided by sqrt(explained_variance_) when
// whiten is set.
#include "io/sklearn_pca.h"

#include "io/pickle.h"
#include "util/error.h"

namespace vpr {
namespace {

std::string DtypeName(const py::NdArray& a, const std::string& what) {
  const py::DtypeInfo t = py::ParseDescr(a.dtype, what);
  if (t.kind == 'f' && t.itemsize == 4) return "float32";
  if (t.kind == 'f' && t.itemsize == 8) return "float64";
  ThrowInput("{}: dtype {}, expected float32 or float64", what, a.dtype);
}

}  // namespace

SklearnPca LoadSklearnPca(const fs::path& path) {
  const std::string file = path.string();
  const py::ValuePtr v = py::LoadPickle(path);
  if (v->kind != py::Kind::kObject || v->object.name != "PCA" || !v->object.state ||
      v->object.state->kind != py::Kind::kDict)
    ThrowInput("{}: holds a {}, expected a pickled sklearn.decomposition.PCA with its state",
               file, v->kind == py::Kind::kObject ? v->object.module + "." + v->object.name : py::KindName(v->kind));
  const py::Value& st = *v->object.state;
  auto field = [&](const char* key) { return file + ": field " + key; };
  auto array = [&](const char* key) -> const py::NdArray& { return st.Get(key, file)->AsArray(field(key)); };

  SklearnPca p;
  const py::NdArray& comp = array("components_");
  if (comp.shape.size() != 2)
    ThrowInput("{}: expected shape [n_components, n_features], got {}", field("components_"), comp.shape);
  p.dtype = DtypeName(comp, field("components_"));
  p.n_components = comp.shape[0];
  p.n_features = comp.shape[1];
  p.components = comp.ToFloats(field("components_"));

  auto vec = [&](const char* key, int64_t n, bool optional) {
    const py::ValuePtr x = st.Find(key);
    if (!x || x->IsNone()) {
      if (optional) return std::vector<float>();
      ThrowInput("{}: missing", field(key));
    }
    const py::NdArray& a = x->AsArray(field(key));
    DtypeName(a, field(key));
    if (a.shape != std::vector<int64_t>{n}) {
      if (optional && a.size() == 0) return std::vector<float>();
      ThrowInput("{}: expected shape [{}], got {}", field(key), n, a.shape);
    }
    return a.ToFloats(field(key));
  };
  p.mean = vec("mean_", p.n_features, false);
  p.explained_variance = vec("explained_variance_", p.n_components, false);
  p.explained_variance_ratio = vec("explained_variance_ratio_", p.n_components, true);
  p.singular_values = vec("singular_values_", p.n_components, true);

  py::ValuePtr nc = st.Find("n_components_");
  if (!nc || nc->IsNone()) nc = st.Find("n_components");
  if (nc && !nc->IsNone() && nc->kind != py::Kind::kFloat && nc->kind != py::Kind::kStr) {
    const int64_t k = nc->AsInt(field("n_components_"));
    if (k != p.n_components)
      ThrowInput("{}: is {} but components_ has {} rows", field("n_components_"), k, p.n_components);
  }
  py::ValuePtr nf = st.Find("n_features_in_");
  if (!nf) nf = st.Find("n_features_");  // scikit-learn < 1.0
  if (nf && !nf->IsNone()) {
    const int64_t d = nf->AsInt(field("n_features_in_"));
    if (d != p.n_features)
      ThrowInput("{}: is {} but components_ has {} columns", field("n_features_in_"), d, p.n_features);
  }
  if (const py::ValuePtr ns = st.Find("n_samples_"); ns && !ns->IsNone()) p.n_samples = ns->AsInt(field("n_samples_"));
  if (const py::ValuePtr w = st.Find("whiten"); w && !w->IsNone()) p.whiten = w->AsInt(field("whiten")) != 0;
  if (const py::ValuePtr s = st.Find("svd_solver"); s && !s->IsNone()) p.svd_solver = s->AsStr(field("svd_solver"));
  if (const py::ValuePtr nv = st.Find("noise_variance_"); nv && !nv->IsNone())
    p.noise_variance = nv->AsDouble(field("noise_variance_"));
  if (const py::ValuePtr sv = st.Find("_sklearn_version"); sv && !sv->IsNone())
    p.sklearn_version = sv->AsStr(field("_sklearn_version"));
  return p;
}

void SaveSklearnPca(const fs::path& path, const SklearnPca& p) {
  const std::string file = path.string();
  const int64_t n = p.n_components, d = p.n_features;
  auto check = [&](const char* name, size_t got, int64_t want, bool optional) {
    if (optional && got == 0) return;
    if (static_cast<int64_t>(got) != want)
      Throw("SaveSklearnPca {}: {} has {} values, expected {} (n_components {}, n_features {})", file, name, got, want,
            n, d);
  };
  if (n <= 0 || d <= 0) Throw("SaveSklearnPca {}: n_components {} and n_features {} must be positive", file, n, d);
  check("components", p.components.size(), n * d, false);
  check("mean", p.mean.size(), d, false);
  check("explained_variance", p.explained_variance.size(), n, false);
  check("explained_variance_ratio", p.explained_variance_ratio.size(), n, true);
  check("singular_values", p.singular_values.size(), n, true);
  if (p.dtype != "float32" && p.dtype != "float64")
    ThrowConfig("SaveSklearnPca {}: dtype '{}' must be float32 or float64", file, p.dtype);

  using py::Value;
  auto arr = [&](std::vector<int64_t> shape, const std::vector<float>& v) {
    if (p.dtype == "float32") return Value::Array(py::NdArray::FromFloats(std::move(shape), v));
    return Value::Array(py::NdArray::FromDoubles(std::move(shape), std::vector<double>(v.begin(), v.end())));
  };
  std::vector<std::pair<py::ValuePtr, py::ValuePtr>> s;
  auto put = [&](const char* k, py::ValuePtr x) { s.emplace_back(Value::Str(k), std::move(x)); };
  // The __dict__ of a fitted scikit-learn 1.2 PCA, in its order; unknown hyper-parameters take their defaults.
  put("n_components", Value::Int(n));
  put("copy", Value::Bool(true));
  put("whiten", Value::Bool(p.whiten));
  put("svd_solver", Value::Str(p.svd_solver));
  put("tol", Value::Float(0.0));
  put("iterated_power", Value::Str("auto"));
  put("n_oversamples", Value::Int(10));
  put("power_iteration_normalizer", Value::Str("auto"));
  put("random_state", Value::None());
  put("n_features_in_", Value::Int(d));
  put("_fit_svd_solver", Value::Str(p.svd_solver));
  put("mean_", arr({d}, p.mean));
  put("n_samples_", Value::Int(p.n_samples));
  put("components_", arr({n, d}, p.components));
  put("n_components_", Value::Int(n));
  put("explained_variance_", arr({n}, p.explained_variance));
  put("explained_variance_ratio_", arr({static_cast<int64_t>(p.explained_variance_ratio.size())}, p.explained_variance_ratio));
  put("singular_values_", arr({static_cast<int64_t>(p.singular_values.size())}, p.singular_values));
  put("noise_variance_", Value::Float(p.noise_variance));
  put("_sklearn_version", Value::Str(p.sklearn_version.empty() ? "1.2.1" : p.sklearn_version));

  py::Object o;
  o.module = "sklearn.decomposition._pca";
  o.name = "PCA";
  o.state = Value::Dict(std::move(s));
  py::Value v;
  v.kind = py::Kind::kObject;
  v.object = std::move(o);
  py::SavePickle(path, v, 4);
}

}  // namespace vpr
