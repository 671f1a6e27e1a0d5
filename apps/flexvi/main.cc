// flexvi: one binary, one subcommand per question. Results go to stdout (--json for
// machines), progress to stderr. Bad input: one line on stderr and exit code 2.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <new>

#include <malloc.h>

#include <glog/logging.h>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>

#include "common.h"
#include "flexvi/core/error.h"
#include "flexvi/core/output_set.h"
#include "flexvi/core/text.h"

namespace {

// Every floating-point option of every subcommand refuses NaN and infinity (CLI11's
// range checks let NaN through: every comparison with it is false).
void RequireFiniteNumbers(CLI::App* app) {
  const CLI::Validator finite(
      [](std::string& value) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(value.c_str(), &end);
        if (end != value.c_str() && *end == '\0' && !std::isfinite(v))
          return "must be a finite number, not " + value;
        return "";
      },
      "", "FINITE");
  for (CLI::Option* option : app->get_options())
    if (option->get_type_name().find("FLOAT") != std::string::npos) option->check(finite);
  for (CLI::App* sub : app->get_subcommands([](CLI::App*) { return true; })) RequireFiniteNumbers(sub);
}

// The arguments no option took, when they are existing files: what an unquoted glob
// becomes (the shell expands it into many arguments, the option takes the first).
// Empty when some extra argument is not a file.
std::string ExtraFiles(const CLI::App& app) {
  const std::vector<std::string> extras = app.remaining(true);
  if (extras.empty()) return "";
  for (const auto& f : extras) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(f, ec)) return "";
  }
  std::string out = std::to_string(extras.size()) + (extras.size() > 1 ? " files were" : " file was") +
                    " given where one argument was expected (" + flexvi::Quote(extras[0]);
  if (extras.size() > 1) out += ", " + flexvi::Quote(extras[1]);
  out += extras.size() > 2 ? ", ...)" : ")";
  return out + ": the shell expanded an unquoted glob";
}

}  // namespace

int main(int argc, char** argv) {
  // First, before any thread: an interrupt removes staged outputs (core/output_set.h).
  flexvi::RemoveTemporariesOnInterrupt();
  // Freed images stay with the process for the next image: with glibc's defaults each
  // 1.4 MB image buffer is a fresh mmap, page-faulted in and copied into. Detecting 96
  // images took 15 000-30 000 page faults and 0.13-0.35 s of system time; now 4 500 and
  // 0.05 s, for 4 MB more peak memory (docs/benchmarks.md, "Freed memory kept"). A
  // long-running `flexvi serve` keeps up to 128 MB freed per heap for its next job. If
  // glibc refuses a setting, only the speed is lost.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
  // Ceres logs through glog: its INFO and WARNING lines are not for the user (results and
  // problems are reported by flexvi itself).
  google::InitGoogleLogging(argv[0]);
  FLAGS_minloglevel = google::GLOG_ERROR;
  FLAGS_logtostderr = true;
  // OpenCV's warnings ("[ WARN:0@0.5] ... TIFFRGBAImageOK: Sorry, can not handle images
  // with 32-bit samples") and the texts its image decoders write to std::cerr ("imdecode_
  // (''): can't read data: OpenCV(4.6.0) ...") are not for the user either: flexvi says
  // what went wrong in its own one line. flexvi itself never writes to std::cerr.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  std::cerr.setstate(std::ios_base::badbit);
  CLI::App app{"flexvi: calibration of cameras, stereo rigs and hand-eye setups"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "flexvi 0.1.0");
  auto* calibrate = app.add_subcommand("calibrate", "calibrate a camera, a stereo rig or a hand-eye setup")->require_subcommand(1);
  auto* synth = app.add_subcommand("synth", "synthesise data with known ground truth")->require_subcommand(1);
  flexvi::app::AddCalibrateCamera(calibrate);
  flexvi::app::AddCalibrateHandEye(calibrate);
  flexvi::app::AddCalibrateStereo(calibrate);
  auto* check = app.add_subcommand("check", "accuracy checks of a calibration")->require_subcommand(1);
  flexvi::app::AddCheckStereo(check);
  flexvi::app::AddRectify(&app);
  flexvi::app::AddTriangulate(&app);
  flexvi::app::AddLocate(&app);
  auto* experiment = app.add_subcommand("experiment", "statistical methods over many calibrations")->require_subcommand(1);
  flexvi::app::AddExperimentTrueIntrinsics(experiment);
  flexvi::app::AddExperimentHandEyeOutliers(experiment);
  flexvi::app::AddExperimentStereoRepeatability(experiment);
  flexvi::app::AddSynthHandEye(synth);
  flexvi::app::AddDetect(&app);
  flexvi::app::AddUndistort(&app);
  flexvi::app::AddSynthCamera(synth);
  flexvi::app::AddDemo(&app);
  flexvi::app::AddServe(&app);
  flexvi::app::AddClient(&app);
  flexvi::app::AddKeygen(&app);
  flexvi::app::AddBoard(&app);
  flexvi::app::AddReport(&app);
  flexvi::app::AddCapture(&app);
  auto* compare = app.add_subcommand("compare", "how two calibrations differ")->require_subcommand(1);
  flexvi::app::AddCompare(compare);
  flexvi::app::AddValidate(&app);
  flexvi::app::AddOptions(&app);
  RequireFiniteNumbers(&app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ExtrasError& e) {
    const std::string files = ExtraFiles(app);
    if (!files.empty()) {
      std::fprintf(stderr, "flexvi: error: %s; quote it (--images 'shots/*.jpg', --left 'cam1_*.jpg') so "
                           "that flexvi expands it, not the shell\n", files.c_str());
    } else {
      std::fprintf(stderr, "flexvi: error: %s (see --help)\n", flexvi::ShortReason(e.what(), 200).c_str());
    }
    return 2;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "flexvi: error: %s (see --help)\n", flexvi::ShortReason(e.what(), 200).c_str());
    return 2;
  } catch (const flexvi::Error& e) {
    std::fprintf(stderr, "flexvi: error: %s\n", e.what());
    return 2;
  } catch (const cv::Exception& e) {
    std::fprintf(stderr, "flexvi: error: OpenCV could not process the input (%s)\n",
                 flexvi::ShortReason(e.err).c_str());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "flexvi: error: out of memory: the input is too large for this machine "
                         "(fewer or smaller images or poses)\n");
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    std::fprintf(stderr, "flexvi: error: %s\n", flexvi::ShortReason(e.what(), 200).c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexvi: internal error: %s (please report it)\n", e.what());
    return 1;
  }
  return 0;
}
