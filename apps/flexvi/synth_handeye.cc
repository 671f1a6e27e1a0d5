// flexvi synth handeye: a pose set for a known T_flange_camera, with noise and outliers.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "common.h"
#include "range_validator.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/output_set.h"
#include "flexvi/synth/handeye_poses.h"

namespace flexvi::app {

namespace {


struct SynthHandEyeArgs {
  std::string output;
  SynthHandEyeOptions options;
  double x_rotation_deg = -1;  // < 0: the default X
};

void Run(const SynthHandEyeArgs& a) {
  OutputSet outputs;
  outputs.AddFile(a.output);
  SynthHandEyeOptions o = a.options;
  if (a.x_rotation_deg >= 0) o.x_rotation_vector = o.x_rotation_vector.normalized() * (a.x_rotation_deg * M_PI / 180.0);
  const SynthHandEyeSet s = MakeSyntheticHandEye(o);
  nlohmann::json doc = nlohmann::json::parse(PoseSetToJson(s.poses));
  doc["truth"] = {{"T_flange_camera", MatrixJson(s.T_flange_camera.Matrix())},
                  {"T_base_target", MatrixJson(s.T_base_target.Matrix())},
                  {"outlier_poses", s.outliers}};
  outputs.Write(a.output, FiniteJsonText(doc));
  outputs.Commit();
  std::printf("wrote %zu poses (%zu outliers) to %s; the truth is in its \"truth\" entry\n",
              s.poses.T_base_flange.size(), s.outliers.size(), a.output.c_str());
}

}  // namespace

void AddSynthHandEye(CLI::App* synth) {
  auto args = std::make_shared<SynthHandEyeArgs>();
  auto* cmd = synth->add_subcommand("handeye", "robot and camera poses for a known hand-eye transform");
  auto& o = args->options;
  cmd->add_option("-o,--output", args->output, "JSON pose file to write")->required();
  cmd->add_option("--poses", o.num_poses, "number of poses")->check(CLI::Range(3, 100000))->capture_default_str();
  cmd->add_option("--distance", o.camera_distance, "camera to target, mm")->check(InRange(1e-3, 1e6))->capture_default_str();
  cmd->add_option("--max-rotation", o.max_rotation_deg, "flange rotations up to, degrees")->check(InRange(0.0, 180.0))->capture_default_str();
  cmd->add_option("--rotation-noise", o.rotation_noise_deg, "degrees, on every pose")->check(InRange(0.0, 180.0))->capture_default_str();
  cmd->add_option("--translation-noise", o.translation_noise, "mm, on every pose")->check(InRange(0.0, 1e6))->capture_default_str();
  cmd->add_option("--half-turns", o.num_half_turns,
                  "extra poses: earlier ones with the camera turned by --half-turn-deg about its optical axis")
      ->check(CLI::Range(0, 100000))->capture_default_str();
  cmd->add_option("--half-turn-deg", o.half_turn_deg, "degrees, for --half-turns")->check(InRange(-360.0, 360.0))->capture_default_str();
  cmd->add_option("--x-rotation-deg", args->x_rotation_deg,
                  "turn the true T_flange_camera by this angle about its default axis (default: its own, 75.6 degrees)")
      ->check(InRange(0.0, 360.0));
  cmd->add_option("--outliers", o.num_outliers, "camera poses with a large extra error")->check(CLI::Range(0, 99999))->capture_default_str();
  cmd->add_option("--seed", o.seed, "random seed")
      ->check(SeedNumber())
      ->capture_default_str();
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
