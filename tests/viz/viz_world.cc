#include "viz_world.h"

#include "experiment/run_file.h"
#include "synth/synth.h"
#include "test_support.h"

namespace vpr::test {

const VizWorld& TinyVizWorld() {
  static const VizWorld w = [] {
    VizWorld v;
    v.data = ProcessTempRoot() / "viz-tiny";
    synth::WriteSynthDataset(synth::SynthOptions::Preset("tiny"), v.data);
    v.results = ProcessTempRoot() / "viz-results";
    EnsureDir(v.results);
    WriteFileAtomic(v.results / "run.yaml", R"(
name: viz
dataset: dataset.yaml
pipeline:
  pca: {components: 16}
  eval: {recall_at: [1, 5]}
variants:
  - label: SegVLAD o1
    regions: {order: 1}
  - label: AnyLoc
    regions: {source: global, order: 0}
    pca: {enabled: false}
)");
    RunFileOptions o;
    o.config = (v.results / "run.yaml").string();
    o.data_root = v.data.string();
    o.out = v.results.string();
    o.threads = 2;
    RunConfigFile(o);
    return v;
  }();
  return w;
}

}  // namespace vpr::test
