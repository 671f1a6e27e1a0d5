#include "flexvi/report/result_schema.h"

#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "flexvi/core/error.h"
#include "flexvi/core/text.h"

namespace flexvi::report_internal {

namespace {

using nlohmann::json;

// A rule checks a value found at `path` (as a person would write it: "pairs[3].left")
// and throws Error naming the path when the value does not fit.
using Rule = std::function<void(const json& v, const std::string& path)>;

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw Error((path.empty() ? std::string("the result") : path) + " " + what);
}

std::string KeyPath(const std::string& path, const std::string& key) {
  // Keys from the file (a map's) may hold anything: quoted unless plain.
  const bool plain = !key.empty() && key.size() <= 40 && key.find_first_not_of(
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") == std::string::npos;
  const std::string k = plain ? key : Quote(key, 40);
  return path.empty() ? k : path + "." + k;
}

std::string IndexPath(const std::string& path, size_t i) { return path + "[" + std::to_string(i) + "]"; }

Rule Number() {
  return [](const json& v, const std::string& path) {
    if (!v.is_number()) Fail(path, "must be a number");
  };
}

Rule Integer(long lo, long hi) {
  return [lo, hi](const json& v, const std::string& path) {
    const std::string want = "must be an integer in " + std::to_string(lo) + ".." + std::to_string(hi);
    if (!v.is_number()) Fail(path, want);
    const double d = v.get<double>();
    if (!(d >= lo && d <= hi) || d != std::floor(d)) Fail(path, want);
  };
}

Rule Text() {
  return [](const json& v, const std::string& path) {
    if (!v.is_string()) Fail(path, "must be a text");
  };
}

Rule Flag() {
  return [](const json& v, const std::string& path) {
    if (!v.is_boolean()) Fail(path, "must be true or false");
  };
}

// Shown as it is (a number, a status text such as "fixed", null: not computed).
Rule Anything() {
  return [](const json&, const std::string&) {};
}

Rule Nullable(Rule r) {
  return [r](const json& v, const std::string& path) {
    if (!v.is_null()) r(v, path);
  };
}

constexpr size_t kAny = std::numeric_limits<size_t>::max();

Rule List(Rule element, size_t min = 0, size_t max = kAny) {
  return [element, min, max](const json& v, const std::string& path) {
    if (!v.is_array()) Fail(path, "must be a list");
    if (v.size() < min || v.size() > max)
      Fail(path, min == max ? "must hold " + std::to_string(min) + " elements"
                 : max == kAny ? "must hold at least " + std::to_string(min) + " elements"
                               : "must hold " + std::to_string(min) + " to " + std::to_string(max) + " elements");
    for (size_t i = 0; i < v.size(); ++i) element(v[i], IndexPath(path, i));
  };
}

// Exactly n numbers, said so in one message.
Rule Numbers(size_t n) {
  return [n](const json& v, const std::string& path) {
    bool ok = v.is_array() && v.size() == n;
    for (size_t i = 0; ok && i < n; ++i) ok = v[i].is_number();
    if (!ok) Fail(path, "must be " + std::to_string(n) + " numbers");
  };
}

Rule Matrix(size_t rows, size_t cols) {
  return [rows, cols](const json& v, const std::string& path) {
    bool ok = v.is_array() && v.size() == rows;
    for (size_t r = 0; ok && r < rows; ++r) {
      ok = v[r].is_array() && v[r].size() == cols;
      for (size_t c = 0; ok && c < cols; ++c) ok = v[r][c].is_number();
    }
    if (!ok) Fail(path, "must be a " + std::to_string(rows) + " x " + std::to_string(cols) + " matrix (a list of " +
                            std::to_string(rows) + " rows of " + std::to_string(cols) + " numbers)");
  };
}

// A fixed-length list whose elements have their own rules.
Rule Tuple(std::vector<Rule> elements, const std::string& what) {
  return [elements, what](const json& v, const std::string& path) {
    if (!v.is_array() || v.size() != elements.size()) Fail(path, "must be " + what);
    for (size_t i = 0; i < elements.size(); ++i) elements[i](v[i], IndexPath(path, i));
  };
}

struct Key {
  std::string name;
  Rule rule;
  bool required;
};
Key Req(std::string name, Rule r) { return {std::move(name), std::move(r), true}; }
Key Opt(std::string name, Rule r) { return {std::move(name), std::move(r), false}; }

// Objects: the listed keys (others are ignored), then `also` for what ties fields together.
using Also = std::function<void(const json& o, const std::string& path)>;
Rule Object(std::vector<Key> keys, Also also = nullptr) {
  return [keys, also](const json& v, const std::string& path) {
    if (!v.is_object()) Fail(path, "must be an object ({...})");
    for (const auto& k : keys) {
      const auto it = v.find(k.name);
      if (it == v.end()) {
        if (k.required) Fail(KeyPath(path, k.name), "is missing");
        continue;
      }
      k.rule(*it, KeyPath(path, k.name));
    }
    if (also) also(v, path);
  };
}

// An object of any keys, each value fitting `value`.
Rule Map(Rule value) {
  return [value](const json& v, const std::string& path) {
    if (!v.is_object()) Fail(path, "must be an object ({...})");
    for (const auto& [k, e] : v.items()) value(e, KeyPath(path, k));
  };
}

// `a` when the value is of `a`'s JSON type `type`, else `b`.
Rule Either(json::value_t type, Rule a, Rule b) {
  return [type, a, b](const json& v, const std::string& path) { (v.type() == type ? a : b)(v, path); };
}

bool IsNumber(const json& o, const char* key) { return o.contains(key) && o.at(key).is_number(); }

// --- The camera (a camera result, or one camera of a stereo result's report_cameras) ---

Rule UncertaintyMap() {
  return Object({Req("label", Text()), Req("at_infinity", Flag()), Req("distance", Nullable(Number())),
                 Req("cols", Integer(1, 1000)), Req("rows", Integer(1, 1000)),
                 Req("std_dev_px", List(List(Nullable(Number()))))},
                [](const json& m, const std::string& path) {
                  if (!m["at_infinity"].get<bool>() && !m["distance"].is_number())
                    Fail(KeyPath(path, "distance"), "must be a number (the map is not at infinity)");
                  const size_t rows = m["rows"].get<size_t>(), cols = m["cols"].get<size_t>();
                  const json& g = m["std_dev_px"];
                  bool ok = g.size() == rows;
                  for (size_t r = 0; ok && r < rows; ++r) ok = g[r].size() == cols;
                  if (!ok)
                    Fail(KeyPath(path, "std_dev_px"), "must be " + std::to_string(rows) + " rows of " +
                                                          std::to_string(cols) + " cells (its rows and cols)");
                });
}

Rule CameraObject(bool top_level) {
  const Rule view = Object({Req("file", Text()), Req("rms_px", Number()), Opt("flagged", Flag()),
                            Opt("flag_reason", Text()), Opt("corners", List(Numbers(4))),
                            Opt("T_camera_target", Object({Req("rotation_vector", Numbers(3)),
                                                           Req("translation", Numbers(3))}))});
  std::vector<Key> keys = {
      Req("camera_matrix", Matrix(3, 3)),
      Req("distortion_coefficients",
          [](const json& v, const std::string& path) {
            if (!v.is_array() || (v.size() != 5 && v.size() != 8)) Fail(path, "must be 5 or 8 numbers");
            Numbers(v.size())(v, path);
          }),
      Req("image_width", Integer(1, 100000)),
      Req("image_height", Integer(1, 100000)),
      Opt("std_dev", Map(Anything())),
      Opt("std_dev_covariance", Map(Anything())),
      Opt("std_dev_method", Nullable(Text())),
      Opt("unit", Text()),
      Req("views_used", List(view)),
      Opt("views_rejected", List(Object({Req("file", Text()), Opt("reason", Text())}))),
      Opt("coverage", Object({Opt("warnings", List(Text()))})),
      Opt("projection_uncertainty",
          Object({Req("computed", Flag()), Opt("reason", Text()), Opt("method", Text()),
                  Opt("maps", List(UncertaintyMap()))},
                 [](const json& pu, const std::string& path) {
                   if (pu["computed"].get<bool>()) {
                     if (!pu.contains("method")) Fail(KeyPath(path, "method"), "is missing");
                     if (!pu.contains("maps")) Fail(KeyPath(path, "maps"), "is missing");
                   } else if (!pu.contains("reason")) {
                     Fail(KeyPath(path, "reason"), "is missing (the maps were not computed)");
                   }
                 })),
      Opt("rejected_corners", List(Object({Req("file", Text()), Req("point", Integer(0, 1000000000)),
                                           Req("residual_px", Number()), Opt("pixel", Numbers(2)),
                                           Opt("residual", Numbers(2))}))),
      Opt("target_extent", Numbers(4)),
      Opt("board_warp", Object({Opt("value", Numbers(2))})),
  };
  if (top_level)
    for (Key k : {Req("rms", Number()), Opt("distortion_model", Text()), Opt("pattern", Text()),
                  Opt("converged", Flag()), Opt("solver_message", Text()), Opt("warnings", List(Text())),
                  Opt("mixed_cameras", Object({Opt("looks_mixed", Flag()), Opt("warning", Text())}))})
      keys.push_back(k);
  return Object(keys, [](const json& cam, const std::string& path) {
    // The board poses are drawn for every view when the first has one.
    const json& views = cam["views_used"];
    if (views.empty() || !views[0].contains("T_camera_target")) return;
    for (size_t i = 0; i < views.size(); ++i)
      if (!views[i].contains("T_camera_target"))
        Fail(KeyPath(IndexPath(KeyPath(path, "views_used"), i), "T_camera_target"),
             "is missing (views_used[0] has one)");
  });
}

// --- Stereo ---

Rule RigStdDev() {
  // An object of the rig's std devs, or a status ("not computed", null).
  return Either(json::value_t::object,
                Object({Req("rotation_vector_deg", List(Anything(), 3, 3)), Req("T", List(Anything(), 3, 3)),
                        Req("baseline", Anything())}),
                Anything());
}

Rule Stereo() {
  const Rule pair = Object({Req("left", Text()), Req("right", Text()), Opt("used", Flag()),
                            Opt("right_renumbered", Flag()), Opt("reason", Text())});
  const Rule fold = Object({Opt("note", Text()), Opt("pairs", List(Object({Req("left", Text())})))});
  return Object(
      {Req("pairs", List(pair)), Req("T", Numbers(3)), Req("R", Matrix(3, 3)), Req("rms", Number()),
       Opt("unit", Text()), Opt("warnings", List(Text())), Opt("metric_note", Text()),
       Opt("std_dev", Object({Opt("rig", RigStdDev())})), Opt("std_dev_covariance", Object({Opt("rig", RigStdDev())})),
       Opt("R_rotation_vector_deg", Numbers(3)), Opt("std_dev_method", Nullable(Text())),
       Opt("focal_scale", Nullable(Number())), Opt("metric_bias_before", Nullable(Number())),
       Opt("metric_bias_after", Nullable(Number())),
       Opt("metric_cross_validation", Nullable(Object({Req("folds", List(fold))}))),
       Opt("unmatched_images", List(Text())),
       Opt("neighbour_distances",
           Object({Opt("reason", Text()), Opt("pairs", List(Object({Req("left", Text())}))),
                   Opt("skipped", List(Text())), Opt("definition", Text())},
                  [](const json& nd, const std::string& path) {
                    if (!nd.contains("reason") && !nd.contains("pairs")) Fail(KeyPath(path, "pairs"), "is missing");
                  })),
       Opt("report_cameras", Object({Req("left", CameraObject(false)), Req("right", CameraObject(false))}))},
      [](const json& j, const std::string&) {
        if (IsNumber(j, "focal_scale") && !j.contains("metric_bias_before"))
          Fail("metric_bias_before", "is missing (focal_scale is given)");
        if (IsNumber(j, "focal_scale") && IsNumber(j, "metric_bias_before") && !IsNumber(j, "metric_bias_after"))
          Fail("metric_bias_after", "must be a number (metric_bias_before is one)");
      });
}

// --- Hand-eye ---

Rule HandEye() {
  return Object(
      {Opt("unit", Text()), Opt("method", Text()), Opt("setup", Text()), Opt("pairs", Text()),
       Opt("precision_of", Text()), Opt("T_flange_camera", Matrix(4, 4)), Opt("T_base_camera", Matrix(4, 4)),
       Opt("translation_variance", List(Number())), Opt("std_dev_method", Nullable(Text())),
       Opt("warnings", List(Text())), Opt("notes", List(Text())),
       Opt("movements", List(Object({Req("translation", Number()), Req("rotation_deg", Number())}))),
       Opt("movement_axes", List(Numbers(3)))},
      [](const json& j, const std::string&) {
        const std::string key = "per_pose_" + (j.contains("precision_of") ? j["precision_of"].get<std::string>()
                                                                          : std::string("T_base_target"));
        if (j.contains(key)) List(Object({Req("translation", Numbers(3))}))(j[key], KeyPath("", key));
      });
}

// --- Experiments and comparisons ---

Rule TrueIntrinsics() {
  return Object(
      {Req("parameters", Map(Object({Opt("mean", Anything()), Opt("std", Anything()),
                                     Opt("std_dev_of_mean", Nullable(Number()))}))),
       Opt("model", Text()),
       Opt("all_images", Map(Either(json::value_t::object,
                                    Object({Opt("value", Number()), Opt("std_dev", Anything())}), Number()))),
       Opt("run_values", Map(List(Number()))),
       Opt("spread_vs_size", List(Object({Req("size", Integer(0, 1000000))})))},
      [](const json& j, const std::string&) {
        // A histogram (two values or more) draws the normal fit of its parameter.
        if (!j.contains("run_values")) return;
        for (const auto& [name, values] : j["run_values"].items()) {
          if (values.size() < 2) continue;
          const std::string path = KeyPath("parameters", name);
          if (!j["parameters"].contains(name)) Fail(path, "is missing (run_values has it)");
          for (const char* k : {"mean", "std"})
            if (!IsNumber(j["parameters"][name], k)) Fail(KeyPath(path, k), "must be a number (run_values has it)");
        }
      });
}

Rule HandEyeOutliers() {
  return Object({Opt("unit", Text()), Opt("var_sum_definition", Text()), Opt("notes", List(Text())),
                 Opt("comparison", List(Object({Opt("method", Text()), Opt("var_sum_out_of_sample", List(Number()))}))),
                 Opt("cross_validation",
                     Object({Opt("folds", Number()), Opt("held_out_poses", Number()), Opt("score", Text()),
                             Opt("notes", List(Text())),
                             Opt("methods", List(Object({Opt("method", Text()), Opt("mean_squared_distance", Number()),
                                                         Opt("median_squared_distance", Number())})))})),
                 Opt("sweep", List(Object({Req("threshold", Number()), Req("var_sum", Number()),
                                           Req("variance", Numbers(3))})))});
}

Rule StereoRepeatability() {
  const auto pair = [](size_t n) { return Object({Req("repeatable", Numbers(n)), Req("plain", Numbers(n))}); };
  return Object({Opt("unit", Text()), Req("F_variance", pair(9)), Opt("F_mean", pair(9)), Req("T_variance", pair(3)),
                 Req("R_variance", pair(9))});
}

Rule Difference() {
  std::vector<Key> keys;
  for (const char* k : {"mean_px", "median_px", "max_px", "rotation_deg", "mean_px_uncompensated",
                        "max_px_uncompensated"})
    keys.push_back(Req(k, Number()));
  keys.push_back(Req("grid", Tuple({Integer(1, 100000), Integer(1, 100000)}, "2 integers (columns, rows)")));
  keys.push_back(Req("map", List(Tuple({Number(), Number(), Nullable(Number())}, "3 numbers (x, y, difference)"))));
  return Object(keys);
}

Rule CompareCamera() {
  return [](const json& v, const std::string& path) {
    Difference()(v, path);
    Object({Opt("a", Text()), Opt("b", Text()), Req("image_width", Integer(1, 100000)),
            Req("image_height", Integer(1, 100000))})(v, path);
  };
}

Rule CompareStereo() {
  std::vector<Key> keys = {Opt("unit", Text()), Opt("a", Text()), Opt("b", Text()),
                           Req("image_width", Integer(1, 100000)), Req("image_height", Integer(1, 100000)),
                           Req("left", Difference()), Req("right", Difference())};
  for (const char* k : {"baseline_a", "baseline_b", "baseline_difference", "rotation_difference_deg",
                        "translation_direction_difference_deg"})
    keys.push_back(Req(k, Number()));
  const Rule shift = Tuple({Number(), Number(), Nullable(Number()), Nullable(Number())}, "4 numbers (x, y, dx, dy)");
  keys.push_back(Req("rectification", Object({Req("mean_px", Number()), Req("max_px", Number()),
                                              Req("mean_abs_dy_px", Number()), Req("max_abs_dy_px", Number()),
                                              Req("shifts_left_right", List(List(shift), 0, 2))})));
  return Object(keys);
}

// Every number finite and the nesting bounded, over the whole result (also the fields the
// report shows as they are). Iterative: a hostile file may nest deeply. Paths are built
// only to name a bad value (`with_paths`), after a first pass without them found one.
bool CheckNumbersAndDepth(const json& root, bool with_paths) {
  struct Item {
    const json* v;
    std::string path;
    int depth;
  };
  std::vector<Item> stack = {{&root, "", 0}};
  const auto fail = [&](const Item& it, const std::string& what) {
    if (with_paths) Fail(it.path, what);
    return false;
  };
  while (!stack.empty()) {
    Item it = std::move(stack.back());
    stack.pop_back();
    const json& v = *it.v;
    if (v.is_number_float() && !std::isfinite(v.get<double>()))
      return fail(it, "must be a finite number (not inf or NaN)");
    if (!v.is_structured()) continue;
    if (it.depth >= 64) return fail(it, "is nested deeper than 64 levels");
    if (v.is_array()) {
      for (size_t i = v.size(); i-- > 0;)
        stack.push_back({&v[i], with_paths ? IndexPath(it.path, i) : std::string(), it.depth + 1});
    } else {
      for (auto e = v.rbegin(); e != v.rend(); ++e)
        stack.push_back({&e.value(), with_paths ? KeyPath(it.path, e.key()) : std::string(), it.depth + 1});
    }
  }
  return true;
}

}  // namespace

void ValidateResult(const json& j) {
  if (!j.is_object() || !j.contains("report_kind") || !j["report_kind"].is_string())
    throw Error("the result has no report_kind: give a result JSON that flexvi wrote (the --json of a calibrate "
                "or compare command, or an experiment's summary.json)");
  static const std::map<std::string, std::function<Rule()>> kinds = {
      {"camera", [] { return CameraObject(true); }},
      {"stereo", Stereo},
      {"handeye", HandEye},
      {"experiment-true-intrinsics", TrueIntrinsics},
      {"experiment-handeye-outliers", HandEyeOutliers},
      {"experiment-stereo-repeatability", StereoRepeatability},
      {"compare-camera", CompareCamera},
      {"compare-stereo", CompareStereo}};
  const std::string kind = j["report_kind"].get<std::string>();
  const auto it = kinds.find(kind);
  if (it == kinds.end())
    throw Error("the result's report_kind " + Quote(kind, 40) + " is not one flexvi knows (camera, stereo, "
                "handeye, experiment-true-intrinsics, experiment-handeye-outliers, experiment-stereo-repeatability, "
                "compare-camera, compare-stereo)");
  if (!CheckNumbersAndDepth(j, false)) CheckNumbersAndDepth(j, true);
  it->second()(j, "");
}

}  // namespace flexvi::report_internal
