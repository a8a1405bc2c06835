// The paper's Sec. V tables on our simulator (cairn bench paper --table N): closed-loop
// exploration trials in one process (exploration_trial.hpp), many at once on the machine's
// cores; each table is written as markdown, CSV and an SVG chart, and says how long it took.
//
//   2  ATE per localization variant (odom = the raw odometry of the same runs; ours, ours-scpp,
//      dense; LiDAR-Iris is in Table 1 only: it is not sent between robots) across worlds
//      like the paper's: urban (dense, loop-rich), open (sparse), industrial (aliasing),
//      suburban (large, loop-scarce)
//   3  ATE, loops and traffic under radio delay; 4 the same under bandwidth caps
//   5  scaling 3-6 robots: traffic by type and compute times
//   6  planning ablation over seeds (mean and std): exploration time, distance, loop closures,
//      overlap distance, path balance; the gain of mdvrp+loop over mtsp
//   7  exploration x localization: exploration time and ATE per combination (the paper's VII-VIII)
//   9  traffic by type: ours against the dense-sharing baseline
// Table 1 (descriptor recall) is `cairn bench recall`.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "cairn/result.hpp"

namespace cairn::evaluation {

struct PaperOptions {
  bool quick = false;           ///< short runs and fewer seeds (the test suite's version)
  std::string out_dir = "results/paper";
  int jobs = 2;                 ///< trials at once
  int seeds = 0;                ///< table 6's seeds; 0: 10 (quick: 2)
  double drift_scale = 1.0;     ///< every trial's odometry drift relative to the default
  std::function<void(const std::string&)> progress;
};

struct PaperTable {
  int number = 0;
  std::string title;
  std::string markdown;
  std::vector<std::string> files;
  double seconds = 0;           ///< wall time to produce it
};

const std::vector<int>& PaperTableNumbers();

/// Errors name an unknown table, an unwritable directory or a trial that failed.
Result<PaperTable> RunPaperTable(int number, const PaperOptions& options);

}  // namespace cairn::evaluation
