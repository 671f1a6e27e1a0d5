#include "flexvi/experiments/true_intrinsics_experiment.h"

#include <future>
#include <sstream>

#include "flexvi/core/error.h"

namespace flexvi {

void TrueIntrinsicsChoices::Check() const {
  Require(runs >= 2 && runs <= 1000000, "the number of subsets must be in 2..1000000");
  Require(size >= 3 && size <= 100000, "a subset must hold 3..100000 images");
  for (int n : sizes) Require(n >= 3 && n <= 100000, "every subset size must be in 3..100000");
  Require(sizes.size() <= 100, "at most 100 subset sizes");
  Require(threads >= 0, "the number of threads must be 0 (all cores) or more");
}

TrueIntrinsicsOptions TrueIntrinsicsChoices::ToOptions() const {
  Check();
  TrueIntrinsicsOptions o;
  o.subset_size = size;
  o.num_subsets = runs;
  o.seed = seed;
  o.threads = threads;
  if (full_model) o.calibration = MonoCalibrationOptions();
  o.calibration.compute_std_dev = false;  // the runs' spread is the measure here
  // Each run's parameters to about 1e-5 of their spread: looser than a single calibration.
  o.calibration.function_tolerance = 1e-9;
  o.Check();
  return o;
}

std::string TrueIntrinsicsChoices::ModelName() const {
  return full_model ? "default (board bow + corner rejection, as calibrate camera)"
                    : "OpenCV (flat board, no corner rejection: the 2014 method)";
}

std::vector<int> ParseSubsetSizes(const std::string& text) {
  std::vector<int> sizes;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    size_t used = 0;
    int n = 0;
    try {
      n = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    Require(used > 0 && used == item.size(),
            "subset sizes '" + text + "' are not a comma-separated list of numbers (e.g. 8,12,20)");
    sizes.push_back(n);
  }
  return sizes;
}

TrueIntrinsicsExperiment RunTrueIntrinsicsExperiment(const Pattern& pattern, const std::vector<ViewObservations>& views,
                                                     int width, int height, const TrueIntrinsicsChoices& choices,
                                                     const ProgressFn& progress) {
  const TrueIntrinsicsOptions o = choices.ToOptions();
  TrueIntrinsicsExperiment e;
  e.pattern = pattern;
  e.choices = choices;
  e.views = views.size();
  // The single calibrations on all images, for comparison, run beside the subsets: their
  // solves are serial, and the subsets keep the other core busy meanwhile.
  auto whole_set = std::async(std::launch::async, [&] {
    // With its bootstrap std devs, as calibrate camera's: the covariance's are 2-5x too
    // small on real images (docs/uncertainty.md). They cost about 5 CPU seconds on 120 views.
    MonoCalibrationOptions all_options = o.calibration;
    all_options.compute_std_dev = true;
    all_options.function_tolerance = MonoCalibrationOptions().function_tolerance;
    e.all_images = CalibrateCamera(views, width, height, all_options);
    // The model decides the numbers: on boards that bow, the flat model's focal length and
    // principal point sit tens of pixels from the default model's.
    if (!choices.full_model) e.default_all = CalibrateCamera(views, width, height, MonoCalibrationOptions());
  });
  try {
    e.result = EstimateTrueIntrinsics(views, width, height, o, progress);
  } catch (...) {
    whole_set.wait();  // it reads `views` and writes `e`
    throw;
  }
  whole_set.get();
  for (int n : choices.sizes) {
    TrueIntrinsicsOptions on = o;
    on.subset_size = n;
    const TrueIntrinsicsResult rn = EstimateTrueIntrinsics(views, width, height, on, RenamedStage(progress, "subset size " + std::to_string(n)));
    SubsetSizeSpread s;
    s.size = n;
    s.runs_kept = rn.runs_kept;
    for (int c = 0; c < kTrueIntrinsicsColumns; ++c) s.std[c] = rn.fits[c].std;
    e.spread.push_back(s);
  }
  return e;
}

}  // namespace flexvi
