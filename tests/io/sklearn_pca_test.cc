// Pickled scikit-learn PCA objects: real pickles from scikit-learn 1.2.1 at several protocols and dtypes
// (tests/data/io/README.md), transform() agreement with scikit-learn, and SaveSklearnPca round trips.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "io/pickle.h"
#include "io/sklearn_pca.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr {
namespace {

fs::path Data(const std::string& name) { return test::DataDir() / "io" / name; }

const nlohmann::json& Expected() {
  static const nlohmann::json j = nlohmann::json::parse(ReadFile(Data("expected.json")));
  return j;
}

std::vector<double> Flat(const nlohmann::json& j) {
  std::vector<double> out;
  if (j.is_array()) {
    for (const auto& x : j) {
      const std::vector<double> sub = Flat(x);
      out.insert(out.end(), sub.begin(), sub.end());
    }
  } else {
    out.push_back(j.get<double>());
  }
  return out;
}

// transform(x) = (x - mean_) @ components_.T / sqrt(explained_variance_) (SPEC section 1.4).
std::vector<double> Transform(const SklearnPca& p, const std::vector<double>& x) {
  const int64_t rows = static_cast<int64_t>(x.size()) / p.n_features;
  std::vector<double> out(rows * p.n_components, 0.0);
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t c = 0; c < p.n_components; ++c) {
      double s = 0;
      for (int64_t k = 0; k < p.n_features; ++k)
        s += (x[r * p.n_features + k] - p.mean[k]) * p.components[c * p.n_features + k];
      out[r * p.n_components + c] = p.whiten ? s / std::sqrt(static_cast<double>(p.explained_variance[c])) : s;
    }
  return out;
}

void ExpectMatches(const SklearnPca& p, const nlohmann::json& e, double tol) {
  EXPECT_EQ(p.n_components, 3);
  EXPECT_EQ(p.n_features, 6);
  EXPECT_EQ(p.n_samples, e["n_samples_"].get<int64_t>());
  EXPECT_TRUE(p.whiten);
  EXPECT_EQ(p.svd_solver, "arpack");
  EXPECT_EQ(p.sklearn_version, "1.2.1");
  const auto check = [&](const std::vector<float>& got, const nlohmann::json& want) {
    const std::vector<double> w = Flat(want);
    ASSERT_EQ(got.size(), w.size());
    for (size_t i = 0; i < w.size(); ++i) EXPECT_NEAR(got[i], w[i], tol * (1 + std::fabs(w[i]))) << i;
  };
  check(p.mean, e["mean_"]);
  check(p.components, e["components_"]);
  check(p.explained_variance, e["explained_variance_"]);
  check(p.explained_variance_ratio, e["explained_variance_ratio_"]);
  check(p.singular_values, e["singular_values_"]);
  EXPECT_NEAR(p.noise_variance, e["noise_variance_"].get<double>(), 1e-6);
  const std::vector<double> got = Transform(p, Flat(Expected()["x_test"]));
  const std::vector<double> want = Flat(e["transform"]);
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-4 * (1 + std::fabs(want[i]))) << i;
}

TEST(SklearnPca, Float32AtProtocols4And5AndDefault) {
  for (const char* f : {"pca_f32_p4.pkl", "pca_f32_p5.pkl", "pca_f32_default.pkl"}) {
    SCOPED_TRACE(f);
    const SklearnPca p = LoadSklearnPca(Data(f));
    EXPECT_EQ(p.dtype, "float32");
    ExpectMatches(p, Expected()["pca_f32"], 1e-6);
  }
}

TEST(SklearnPca, Float64AtProtocol2) {
  const SklearnPca p = LoadSklearnPca(Data("pca_f64_p2.pkl"));
  EXPECT_EQ(p.dtype, "float64");
  ExpectMatches(p, Expected()["pca_f64"], 1e-6);
}

TEST(SklearnPca, RoundTrip) {
  const fs::path dir = test::TempDir();
  for (const char* dtype : {"float32", "float64"}) {
    SklearnPca p = LoadSklearnPca(Data("pca_f32_p4.pkl"));
    p.dtype = dtype;
    SaveSklearnPca(dir / "pca.pkl", p);
    const SklearnPca q = LoadSklearnPca(dir / "pca.pkl");
    EXPECT_EQ(q.dtype, dtype);
    EXPECT_EQ(q.components, p.components);
    EXPECT_EQ(q.mean, p.mean);
    EXPECT_EQ(q.explained_variance, p.explained_variance);
    EXPECT_EQ(q.explained_variance_ratio, p.explained_variance_ratio);
    EXPECT_EQ(q.singular_values, p.singular_values);
    EXPECT_EQ(q.n_samples, p.n_samples);
    EXPECT_EQ(q.whiten, p.whiten);
    EXPECT_EQ(q.noise_variance, p.noise_variance);
    EXPECT_EQ(q.sklearn_version, "1.2.1");
    // Same state keys, in the same order, as scikit-learn's own pickle.
    const py::ValuePtr mine = py::LoadPickle(dir / "pca.pkl");
    const py::ValuePtr theirs = py::LoadPickle(Data("pca_f32_p4.pkl"));
    ASSERT_EQ(mine->object.state->dict.size(), theirs->object.state->dict.size());
    for (size_t i = 0; i < mine->object.state->dict.size(); ++i)
      EXPECT_EQ(mine->object.state->dict[i].first->s, theirs->object.state->dict[i].first->s);
    EXPECT_EQ(mine->object.module, "sklearn.decomposition._pca");
  }
  SklearnPca bad = LoadSklearnPca(Data("pca_f32_p4.pkl"));
  bad.mean.pop_back();
  EXPECT_THROW_WITH(SaveSklearnPca(dir / "bad.pkl", bad), "bad.pkl", "mean has 5 values, expected 6");
}

TEST(SklearnPca, ShapeErrorsNameFileFieldAndShapes) {
  const fs::path dir = test::TempDir();
  const py::ValuePtr v = py::LoadPickle(Data("pca_f32_p4.pkl"));
  auto set = [&](const char* key, py::ValuePtr x) {
    for (auto& [k, val] : v->object.state->dict)
      if (k->s == key) val = std::move(x);
  };
  set("mean_", py::Value::Array(py::NdArray::FromFloats({5}, std::vector<float>(5, 0.f))));
  py::SavePickle(dir / "mean.pkl", *v, 4);
  EXPECT_THROW_WITH(LoadSklearnPca(dir / "mean.pkl"), "mean.pkl", "field mean_", "expected shape [6]", "[5]");
  set("mean_", py::Value::Array(py::NdArray::FromFloats({6}, std::vector<float>(6, 0.f))));
  set("explained_variance_", py::Value::Array(py::NdArray::FromInt64s({3}, {1, 2, 3})));
  py::SavePickle(dir / "ev.pkl", *v, 4);
  EXPECT_THROW_WITH(LoadSklearnPca(dir / "ev.pkl"), "ev.pkl", "field explained_variance_", "<i8", "float32 or float64");
  set("explained_variance_", py::Value::Array(py::NdArray::FromFloats({3}, {1, 2, 3})));
  set("components_", py::Value::Array(py::NdArray::FromFloats({18}, std::vector<float>(18, 0.f))));
  py::SavePickle(dir / "comp.pkl", *v, 4);
  EXPECT_THROW_WITH(LoadSklearnPca(dir / "comp.pkl"), "comp.pkl", "field components_", "[n_components, n_features]",
                    "[18]");
  set("components_", py::Value::Array(py::NdArray::FromFloats({3, 6}, std::vector<float>(18, 0.f))));
  set("n_components_", py::Value::Int(4));
  py::SavePickle(dir / "nc.pkl", *v, 4);
  EXPECT_THROW_WITH(LoadSklearnPca(dir / "nc.pkl"), "nc.pkl", "n_components_", "is 4 but components_ has 3 rows");
  py::SavePickle(dir / "list.pkl", *py::Value::List({}), 4);
  EXPECT_THROW_WITH(LoadSklearnPca(dir / "list.pkl"), "list.pkl", "expected a pickled sklearn.decomposition.PCA");
}

}  // namespace
}  // namespace vpr
