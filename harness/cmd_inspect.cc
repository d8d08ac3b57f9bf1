#include <cstdio>

#include "commands.h"
#include "io/inspect.h"

namespace vpr::cli {

Command InspectCommand() {
  return {"inspect", "Validate cache/model files (masks h5, features h5, c_centers.pt, PCA .pkl, .npy) and summarise them",
          [](CLI::App& sub) -> std::function<int()> {
            auto files = std::make_shared<std::vector<std::string>>();
            auto opt = std::make_shared<InspectOptions>();
            sub.add_option("files", *files, "Files to inspect")->required();
            sub.add_flag("--full", opt->full, "Check the values of every image, not only a sample");
            sub.add_option("--sample", opt->sample_images, "Images whose values are checked (default 5)");
            return [files, opt] {
              int failures = 0;
              for (const auto& f : *files) {
                try {
                  std::fputs(InspectFile(f, *opt).c_str(), stdout);
                } catch (const std::exception& e) {
                  std::fprintf(stderr, "error: %s\n", e.what());
                  ++failures;
                }
              }
              return failures ? 2 : 0;
            };
          }};
}

}  // namespace vpr::cli
