#include "viz_world.h"

#include "experiment/run_file.h"
#include "test_support.h"
#include "tiny_world.h"

namespace vpr::test {

const VizWorld& TinyVizWorld() {
  static const VizWorld w = [] {
    VizWorld v;
    v.data = TinyWorld("viz-tiny");
    v.results = ProcessTempRoot() / "viz-results";
    EnsureDir(v.results);
    const fs::path config = WriteTinyRunFile(v.results / "run.yaml", "viz", R"(  - label: SegVLAD o1
    regions: {order: 1}
  - label: AnyLoc
    regions: {source: global, order: 0}
    pca: {enabled: false}
)");
    RunFileOptions o = TinyRunOptions(config, v.data, v.results);
    o.threads = 2;
    RunConfigFile(o);
    return v;
  }();
  return w;
}

}  // namespace vpr::test
