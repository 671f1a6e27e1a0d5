#include "flexvi/report/result_schema.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "flexvi/core/error.h"
#include "flexvi/core/text.h"
#include "flexvi/report/html.h"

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

// The magnitudes a calibration can have: lengths (mm, or the unit of the board) under 1e9
// (a baseline's limit), pixel quantities under 1e7 (the camera files' limit), angles in
// degrees under 360. A result outside them was not written by flexvi (issue 24: a
// 309-digit std dev, a negative variance printed as they were).
constexpr double kMaxLength = 1e9;
constexpr double kMaxPixels = 1e7;
constexpr double kMaxDegrees = 360;
constexpr long kMaxCount = 1000000000;

std::string LimitText(double x) {
  std::string s = Fmt("%g", x);
  for (const char* plus : {"e+0", "e+"})
    if (const size_t at = s.find(plus); at != std::string::npos)
      s.replace(at, std::string(plus).size(), "e");
  return s;
}

// A number in lo..hi.
Rule Between(double lo, double hi) {
  return [lo, hi](const json& v, const std::string& path) {
    if (!v.is_number() || !(v.get<double>() >= lo && v.get<double>() <= hi))
      Fail(path, "must be a number in " + LimitText(lo) + ".." + LimitText(hi));
  };
}

// Exactly n numbers in lo..hi, said so in one message.
Rule NumbersIn(size_t n, double lo, double hi) {
  return [n, lo, hi](const json& v, const std::string& path) {
    bool ok = v.is_array() && v.size() == n;
    for (size_t i = 0; ok && i < n; ++i)
      ok = v[i].is_number() && v[i].get<double>() >= lo && v[i].get<double>() <= hi;
    if (!ok)
      Fail(path, "must be " + std::to_string(n) + " numbers in " + LimitText(lo) + ".." +
                     LimitText(hi));
  };
}

// A std dev as the page shows it: a non-negative number, one of the statuses flexvi
// writes (mono_calibration.cc StdDevStatusName) or null (not computed).
Rule StdDev(double max) {
  return [max](const json& v, const std::string& path) {
    static const char* const kStatuses[] = {"estimated", "fixed",
                                            "not determined by the data", "not computed"};
    if (v.is_null()) return;
    if (v.is_string()) {
      for (const char* s : kStatuses)
        if (v.get<std::string>() == s) return;
    } else if (v.is_number() && v.get<double>() >= 0 && v.get<double>() <= max) {
      return;
    }
    Fail(path, "must be a std dev: a number in 0.." + LimitText(max) +
                   " or one of 'fixed', 'not determined by the data', 'not computed'");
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

// As the camera files' reader (camera_yaml.cc CameraFromStorage) takes one: focal lengths
// of 1 pixel or more, entries under 1e7 pixels, the last row 0 0 1.
Rule CameraMatrix() {
  return [](const json& v, const std::string& path) {
    Matrix(3, 3)(v, path);
    const auto k = [&](int r, int c) { return v[r][c].get<double>(); };
    const bool ok = k(0, 0) >= 1 && k(1, 1) >= 1 && k(0, 0) < kMaxPixels &&
                    k(1, 1) < kMaxPixels && std::abs(k(0, 1)) < kMaxPixels &&
                    std::abs(k(0, 2)) < kMaxPixels && std::abs(k(1, 2)) < kMaxPixels &&
                    k(1, 0) == 0 && k(2, 0) == 0 && k(2, 1) == 0 && k(2, 2) == 1;
    if (!ok)
      Fail(path,
           "must be a camera matrix: focal lengths of 1 to 1e7 pixels, the other entries "
           "under 1e7 pixels, "
           "the last row 0 0 1");
  };
}

// A rotation matrix (rows orthonormal to 1e-3, determinant +1), from row `r0`, column
// `c0`.
bool IsRotation(const json& v, size_t r0, size_t c0) {
  const auto m = [&](size_t r, size_t c) { return v[r0 + r][c0 + c].get<double>(); };
  for (size_t a = 0; a < 3; ++a)
    for (size_t b = 0; b < 3; ++b) {
      const double dot = m(a, 0) * m(b, 0) + m(a, 1) * m(b, 1) + m(a, 2) * m(b, 2);
      if (!(std::abs(dot - (a == b ? 1.0 : 0.0)) < 1e-3)) return false;
    }
  const double det = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) -
                     m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
                     m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
  return det > 0;
}

Rule Rotation() {
  return [](const json& v, const std::string& path) {
    Matrix(3, 3)(v, path);
    if (!IsRotation(v, 0, 0))
      Fail(path, "must be a rotation matrix (orthonormal rows, determinant 1)");
  };
}

// A rigid transform: a rotation, a translation under 1e9, the last row 0 0 0 1.
Rule Transform() {
  return [](const json& v, const std::string& path) {
    Matrix(4, 4)(v, path);
    bool ok = IsRotation(v, 0, 0) && v[3][0] == 0 && v[3][1] == 0 && v[3][2] == 0 &&
              v[3][3] == 1;
    for (size_t r = 0; ok && r < 3; ++r)
      ok = std::abs(v[r][3].get<double>()) <= kMaxLength;
    if (!ok)
      Fail(path,
           "must be a rigid transform: a rotation (orthonormal rows), a translation "
           "under 1e9, the last row "
           "0 0 0 1");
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
  return Object({Req("label", Text()), Req("at_infinity", Flag()),
                 Req("distance", Nullable(Between(0, kMaxLength))),
                 Req("cols", Integer(1, 1000)), Req("rows", Integer(1, 1000)),
                 Req("std_dev_px", List(List(Nullable(Between(0, kMaxPixels)))))},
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
  const Rule view = Object(
      {Req("file", Text()), Req("rms_px", Between(0, kMaxPixels)), Opt("flagged", Flag()),
       Opt("flag_reason", Text()), Opt("points_used", Integer(0, kMaxCount)),
       Opt("points_rejected", Integer(0, kMaxCount)),
       Opt("corners", List(NumbersIn(4, -kMaxPixels, kMaxPixels))),
       Opt("T_camera_target",
           Object({Req("rotation_vector", NumbersIn(3, -7, 7)),
                   Req("translation", NumbersIn(3, -kMaxLength, kMaxLength))}))});
  std::vector<Key> keys = {
      Req("camera_matrix", CameraMatrix()),
      Req("distortion_coefficients",
          [](const json& v, const std::string& path) {
            if (!v.is_array() || (v.size() != 5 && v.size() != 8))
              Fail(path, "must be 5 or 8 numbers");
            NumbersIn(v.size(), -1e6, 1e6)(v, path);
          }),
      Req("image_width", Integer(1, 100000)),
      Req("image_height", Integer(1, 100000)),
      Opt("std_dev", Map(StdDev(kMaxPixels))),
      Opt("std_dev_covariance", Map(StdDev(kMaxPixels))),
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
                     if (!pu.contains("method"))
                       Fail(KeyPath(path, "method"), "is missing");
                     if (!pu.contains("maps")) Fail(KeyPath(path, "maps"), "is missing");
                   } else if (!pu.contains("reason")) {
                     Fail(KeyPath(path, "reason"), "is missing (the maps were not computed)");
                   }
                 })),
      Opt("rejected_corners",
          List(Object({Req("file", Text()), Req("point", Integer(0, kMaxCount)),
                       Req("residual_px", Between(0, kMaxPixels)),
                       Opt("pixel", NumbersIn(2, -kMaxPixels, kMaxPixels)),
                       Opt("residual", NumbersIn(2, -kMaxPixels, kMaxPixels))}))),
      Opt("target_extent", NumbersIn(4, -kMaxLength, kMaxLength)),
      Opt("board_warp", Object({Opt("value", NumbersIn(2, -kMaxLength, kMaxLength))})),
  };
  if (top_level)
    for (Key k :
         {Req("rms", Between(0, kMaxPixels)), Opt("points_used", Integer(0, kMaxCount)),
          Opt("distortion_model", Text()), Opt("pattern", Text()),
          Opt("converged", Flag()), Opt("solver_message", Text()),
          Opt("warnings", List(Text())),
          Opt("mixed_cameras",
              Object({Opt("looks_mixed", Flag()), Opt("warning", Text())}))})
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
                Object({Req("rotation_vector_deg", List(StdDev(kMaxDegrees), 3, 3)),
                        Req("T", List(StdDev(kMaxLength), 3, 3)),
                        Req("baseline", StdDev(kMaxLength))}),
                StdDev(0));
}

Rule Stereo() {
  const Rule rms = Nullable(Between(0, kMaxPixels));
  const Rule pair = Object(
      {Req("left", Text()), Req("right", Text()), Opt("used", Flag()),
       Opt("right_renumbered", Flag()), Opt("reason", Text()), Opt("left_rms_px", rms),
       Opt("right_rms_px", rms), Opt("epipolar_rms_px", rms), Opt("rigid_rms_px", rms)});
  const Rule length = Nullable(Between(-kMaxLength, kMaxLength));
  const Rule per_camera = Map(StdDev(kMaxPixels));
  const Rule fold = Object({Opt("note", Text()), Opt("pairs", List(Object({Req("left", Text())})))});
  return Object(
      {Req("pairs", List(pair)),
       Req("T", NumbersIn(3, -kMaxLength, kMaxLength)),
       Req("R", Rotation()),
       Req("rms", Between(0, kMaxPixels)),
       Opt("pairs_used", Integer(0, kMaxCount)),
       Opt("corners_rejected", Integer(0, kMaxCount)),
       Opt("unit", Text()),
       Opt("warnings", List(Text())),
       Opt("metric_note", Text()),
       Opt("std_dev", Object({Opt("rig", RigStdDev()), Opt("M1_D1", per_camera),
                              Opt("M2_D2", per_camera)})),
       Opt("std_dev_covariance",
           Object({Opt("rig", RigStdDev()), Opt("M1_D1", per_camera),
                   Opt("M2_D2", per_camera)})),
       Opt("R_rotation_vector_deg", NumbersIn(3, -kMaxDegrees, kMaxDegrees)),
       Opt("std_dev_method", Nullable(Text())),
       Opt("focal_scale", Nullable(Between(1e-6, 1e6))),
       Opt("metric_bias_before", length),
       Opt("metric_bias_after", length),
       Opt("metric_cross_validation", Nullable(Object({Req("folds", List(fold))}))),
       Opt("unmatched_images", List(Text())),
       Opt("neighbour_distances",
           Object({Opt("reason", Text()),
                   Opt("pairs",
                       List(Object(
                           {Req("left", Text()), Opt("mean_error", length),
                            Opt("mean_abs_error", Nullable(Between(0, kMaxLength))),
                            Opt("max_abs_error", Nullable(Between(0, kMaxLength)))}))),
                   Opt("skipped", List(Text())), Opt("definition", Text()),
                   Opt("distances", Nullable(Integer(0, kMaxCount))),
                   Opt("mean_error", length),
                   Opt("mean_abs_error", Nullable(Between(0, kMaxLength))),
                   Opt("max_abs_error", Nullable(Between(0, kMaxLength)))},
                  [](const json& nd, const std::string& path) {
                    if (!nd.contains("reason") && !nd.contains("pairs"))
                      Fail(KeyPath(path, "pairs"), "is missing");
                  })),
       Opt("report_cameras", Object({Req("left", CameraObject(false)),
                                     Req("right", CameraObject(false))}))},
      [](const json& j, const std::string&) {
        if (IsNumber(j, "focal_scale") && !j.contains("metric_bias_before"))
          Fail("metric_bias_before", "is missing (focal_scale is given)");
        if (IsNumber(j, "focal_scale") && IsNumber(j, "metric_bias_before") && !IsNumber(j, "metric_bias_after"))
          Fail("metric_bias_after", "must be a number (metric_bias_before is one)");
      });
}

// --- Hand-eye ---

// Its std devs (translation and rotation_deg, 3 each, as flexvi writes them; each key the
// page lists): std devs or lists of 3, or null (not computed).
Rule HandEyeStdDev() {
  return Nullable([](const json& v, const std::string& path) {
    if (!v.is_object()) Fail(path, "must be an object ({...})");
    for (const auto& [k, e] : v.items()) {
      const Rule one =
          StdDev(k.find("rotation") != std::string::npos ? kMaxDegrees : kMaxLength);
      Either(json::value_t::array, List(one, 3, 3), one)(e, KeyPath(path, k));
    }
  });
}

Rule HandEye() {
  const Rule translation = NumbersIn(3, -kMaxLength, kMaxLength);
  return Object(
      {Opt("unit", Text()), Opt("method", Text()), Opt("setup", Text()),
       Opt("pairs", Text()), Opt("precision_of", Text()),
       Opt("T_flange_camera", Transform()), Opt("T_base_camera", Transform()),
       Opt("translation_variance", List(Between(0, kMaxLength * kMaxLength))),
       Opt("translation_variance_sum", Between(0, 3 * kMaxLength * kMaxLength)),
       Opt("rotation_spread_deg", Between(0, kMaxDegrees)),
       Opt("near_half_turn_movements", Integer(0, kMaxCount)),
       Opt("std_dev", HandEyeStdDev()), Opt("std_dev_covariance", HandEyeStdDev()),
       Opt("std_dev_method", Nullable(Text())), Opt("warnings", List(Text())),
       Opt("notes", List(Text())),
       Opt("movements", List(Object({Req("translation", Between(0, kMaxLength)),
                                     Req("rotation_deg", Between(0, kMaxDegrees))}))),
       Opt("movement_axes", List(NumbersIn(3, -kMaxDegrees, kMaxDegrees)))},
      [translation](const json& j, const std::string&) {
        const std::string key = "per_pose_" + (j.contains("precision_of") ? j["precision_of"].get<std::string>()
                                                                          : std::string("T_base_target"));
        if (j.contains(key))
          List(Object({Req("translation", translation)}))(j[key], KeyPath("", key));
        // A movement joins two of the poses: with the per-pose frames given, two of
        // those.
        const long poses = j.contains(key) ? static_cast<long>(j[key].size()) : kMaxCount;
        if (!j.contains("movements")) return;
        for (size_t m = 0; m < j["movements"].size(); ++m)
          for (const char* end : {"i", "j"}) {
            const std::string path = KeyPath(IndexPath("movements", m), end);
            const json& movement = j["movements"][m];
            if (movement.contains(end))
              Integer(0, std::max(0L, poses - 1))(movement[end], path);
          }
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
