// The stereo report, and the data it draws.
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_/IMWRITE_ flags only (image/image_codec.h decodes and encodes)
#include <opencv2/imgproc.hpp>

#include "flexvi/calib/board_extent.h"
#include "flexvi/calib/stereo_geometry.h"
#include "flexvi/core/error.h"
#include "flexvi/image/image_codec.h"
#include "flexvi/target/detect.h"
#include "flexvi/report/figures.h"
#include "flexvi/report/report_internal.h"

namespace flexvi {

using report_internal::json;

void AddStereoReportData(const StereoCalibrationResult& r, const std::vector<StereoPairObservations>& pairs,
                         const ProjectionUncertaintyOptions& map_options, json* j) {
  (*j)["report_kind"] = "stereo";
  ProjectionUncertainty left_maps, right_maps;
  StereoProjectionUncertainty(r, pairs, map_options, &left_maps, &right_maps);
  BoardExtent target = BoardExtent::Empty();
  for (const auto& p : pairs)
    for (const auto& q : p.object_points) target.Include(q);
  json cams = json::object();
  for (const bool left : {true, false}) {
    const Camera& c = left ? r.left : r.right;
    const IntrinsicsStdDev& sd = left ? r.left_std_dev : r.right_std_dev;
    const IntrinsicsStdDev& cov = left ? r.left_std_dev_covariance : r.right_std_dev_covariance;
    const int n = 4 + NumDistortionCoefficients(c.model());
    json sdj = json::object(), covj = json::object();
    for (int i = 0; i < n; ++i) {
      const auto put = [&](json* o, const IntrinsicsStdDev& s) {
        (*o)[IntrinsicNames()[i]] = s.status[i] == StdDevStatus::kEstimated ? json(s.value[i]) : json(StdDevStatusName(s.status[i]));
      };
      put(&sdj, sd);
      put(&covj, cov);
    }
    json k = json::array();
    const Eigen::Matrix3d m = c.CameraMatrix();
    for (int a = 0; a < 3; ++a) k.push_back({m(a, 0), m(a, 1), m(a, 2)});
    cams[left ? "left" : "right"] = {{"camera_matrix", k}, {"distortion_coefficients", c.Distortion()},
                                     {"distortion_model", DistortionModelName(c.model())},
                                     {"image_width", c.width()}, {"image_height", c.height()},
                                     {"std_dev", sdj}, {"std_dev_covariance", covj},
                                     {"std_dev_method", r.std_dev_method}, {"unit", j->value("unit", std::string())},
                                     {"target_extent", {target.x_min, target.x_max, target.y_min, target.y_max}}, {"views_used", json::array()},
                                     {"rejected_corners", json::array()},
                                     {"projection_uncertainty", ProjectionUncertaintyJson(left ? left_maps : right_maps)}};
  }
  const BoardExtent& extent = target;  // as the solver's: over every pair's points
  for (const char* side : {"left", "right"})
    if (j->contains("coverage") && (*j)["coverage"].contains(side)) cams[side]["coverage"] = (*j)["coverage"][side];
  const bool warp = r.board_warp_estimated && extent.Spans();
  // The used pairs as the solver saw them (right views renumbered where it renumbered them).
  std::vector<StereoPairObservations> used;
  for (size_t v = 0; v < r.pairs.size(); ++v) {
    const StereoPairReport& pr = r.pairs[v];
    if (!pr.used) continue;
    const auto it = std::find_if(pairs.begin(), pairs.end(), [&](const StereoPairObservations& p) {
      return p.left_file == pr.left_file && p.right_file == pr.right_file;
    });
    if (it == pairs.end()) continue;
    StereoPairObservations obs = *it;
    if (pr.right_renumbered) std::reverse(obs.right_points.begin(), obs.right_points.end());
    used.push_back(obs);
    // The joint solve's board pose and bow: the residuals are the solver's.
    const Rigid3 T_left_target = v < r.T_left_target.size() ? r.T_left_target[v] : Rigid3();
    for (const bool left : {true, false}) {
      const Rigid3 T = left ? T_left_target : r.T_right_left * T_left_target;
      const Camera& c = left ? r.left : r.right;
      const auto& pts = left ? obs.left_points : obs.right_points;
      std::vector<char> rejected(pts.size(), 0);
      for (int k : left ? pr.left_rejected : pr.right_rejected)
        if (k >= 0 && k < static_cast<int>(pts.size())) rejected[k] = 1;
      json corners = json::array();
      json& rc = cams[left ? "left" : "right"]["rejected_corners"];
      const std::string& file = left ? pr.left_file : pr.right_file;
      int used_points = 0;
      for (size_t k = 0; k < pts.size(); ++k) {
        const Eigen::Vector3d p = warp ? extent.Warped(obs.object_points[k], r.board_warp) : obs.object_points[k];
        const Eigen::Vector2d e = c.Project(T * p) - pts[k];
        if (rejected[k]) {
          rc.push_back({{"file", file}, {"point", static_cast<int>(k)}, {"residual_px", e.norm()},
                        {"pixel", {pts[k].x(), pts[k].y()}}, {"residual", {e.x(), e.y()}}});
          continue;
        }
        ++used_points;
        corners.push_back({pts[k].x(), pts[k].y(), e.x(), e.y()});
      }
      const Eigen::Vector3d rv = T.AxisAngle(), t = T.translation();
      cams[left ? "left" : "right"]["views_used"].push_back(
          {{"file", file},
           {"rms_px", left ? pr.left_rms_px : pr.right_rms_px},
           {"points_used", used_points},
           {"points_rejected", static_cast<int>(pts.size()) - used_points},
           {"flagged", false},
           {"corners", corners},
           {"T_camera_target", {{"rotation_vector", {rv.x(), rv.y(), rv.z()}}, {"translation", {t.x(), t.y(), t.z()}}}}});
    }
  }
  for (const char* side : {"left", "right"})
    if (warp) cams[side]["board_warp"] = {{"value", {r.board_warp.x(), r.board_warp.y()}}};
  (*j)["report_cameras"] = cams;
  // Each used pair's neighbour-distance errors under the final rig (as `check stereo`).
  json nd = {{"definition", "Per used pair, the neighbour-distance errors (docs/conventions.md) under the final rig, "
                            "the pair's board pose fitted rigidly to both views (flexvi check stereo); pairs "
                            "that pose fits worse than 1 px RMS are skipped"}};
  if (used.empty()) {
    nd["reason"] = "no used pair";
  } else {
    const DistanceCheck check = CheckNeighbourDistances({r.left, r.right, r.T_right_left}, used);
    json list = json::array();
    for (const auto& p : check.pairs)
      list.push_back({{"left", p.left_file}, {"right", p.right_file}, {"mean_error", p.mean_error},
                      {"mean_abs_error", p.mean_abs_error}, {"max_abs_error", p.max_abs_error}});
    nd["pairs"] = list;
    nd["skipped"] = check.pairs_skipped;
    nd["distances"] = check.distances;
    if (check.distances > 0) {
      nd["mean_error"] = check.mean_error;
      nd["mean_abs_error"] = check.mean_abs_error;
      nd["max_abs_error"] = check.max_abs_error;
    }
  }
  (*j)["neighbour_distances"] = nd;
}

namespace report_internal {

namespace {

// The first used pair rectified side by side with horizontal guide lines, as an inline JPEG;
// a note when its images cannot be read (moved since, or the report drawn elsewhere).
void RectifiedPairSection(HtmlDocument* doc, const json& j, const ReportOptions& o) {
  doc->Section("rectified", "A rectified pair");
  const json* pair = nullptr;
  for (const auto& p : j.at("pairs"))
    if (p.value("used", false)) {
      pair = &p;
      break;
    }
  if (!pair || !j.contains("report_cameras")) {
    doc->Note("No used pair to show.");
    return;
  }
  const Camera left = CameraFromJson(j["report_cameras"].at("left")), right = CameraFromJson(j["report_cameras"].at("right"));
  const Eigen::MatrixXd r = MatrixFromJson(j.at("R"));
  const auto t = j.at("T").get<std::vector<double>>();
  Require(r.rows() == 3 && r.cols() == 3 && t.size() == 3, "the result's R or T has the wrong size");
  const StereoRig rig{left, right, Rigid3(Eigen::Matrix3d(r), Eigen::Vector3d(t[0], t[1], t[2]))};
  if (!o.read_images) {
    doc->Note("Images are not read for this report: no rectified pair is shown.");
    return;
  }
  cv::Mat l, rr;
  try {
    l = ReadImage(pair->at("left").get<std::string>(), cv::IMREAD_GRAYSCALE);
    rr = ReadImage(pair->at("right").get<std::string>(), cv::IMREAD_GRAYSCALE);
  } catch (const Error& e) {
    doc->Note(std::string("The pair's images could not be read, so no rectified pair is shown: ") + e.what());
    return;
  }
  const cv::Size size(left.width(), left.height());
  if (l.size() != size || rr.size() != size) {
    doc->Note("The pair's images are not the rig's size: no rectified pair is shown.");
    return;
  }
  // A rig from a hostile result may be no rotation: OpenCV's refusal becomes a note.
  std::vector<uchar> jpeg;
  try {
    const StereoRectification rect = Rectify(rig);
    cv::Mat k1, k2, r1, r2, p1, p2, lx, ly, rx, ry, lo, ro, both;
    cv::eigen2cv(Eigen::Matrix3d(left.CameraMatrix()), k1);
    cv::eigen2cv(Eigen::Matrix3d(right.CameraMatrix()), k2);
    cv::eigen2cv(rect.R1, r1);
    cv::eigen2cv(rect.R2, r2);
    cv::eigen2cv(Eigen::MatrixXd(rect.P1), p1);
    cv::eigen2cv(Eigen::MatrixXd(rect.P2), p2);
    cv::initUndistortRectifyMap(k1, left.Distortion(), r1, p1, size, CV_32FC1, lx, ly);
    cv::initUndistortRectifyMap(k2, right.Distortion(), r2, p2, size, CV_32FC1, rx, ry);
    cv::remap(l, lo, lx, ly, cv::INTER_LINEAR);
    cv::remap(rr, ro, rx, ry, cv::INTER_LINEAR);
    cv::hconcat(lo, ro, both);
    const double scale = std::min(1.0, 1600.0 / both.cols);
    cv::resize(both, both, cv::Size(), scale, scale, cv::INTER_AREA);
    cv::cvtColor(both, both, cv::COLOR_GRAY2BGR);
    for (int k = 1; k <= 16; ++k) {
      const int y = k * both.rows / 17;
      cv::line(both, {0, y}, {both.cols - 1, y}, cv::Scalar(0, 200, 0), 1, cv::LINE_AA);
    }
    EncodeImage(".jpg", both, &jpeg, {cv::IMWRITE_JPEG_QUALITY, 85});
  } catch (const cv::Exception&) {
    doc->Note("The rig's R and cameras do not rectify: no rectified pair is shown.");
    return;
  }
  doc->Raw("<figure><img style=\"max-width:100%\" alt=\"rectified pair\" src=\"data:image/jpeg;base64," + Base64(jpeg) +
           "\"><figcaption>" + HtmlEscape(BaseName(pair->at("left").get<std::string>()) + " and " +
                                           BaseName(pair->at("right").get<std::string>())) +
           " rectified (cv::stereoRectify, alpha 0), side by side with horizontal guide lines: corresponding points "
           "lie on one row</figcaption></figure>\n");
}

// Per pair, the neighbour-distance errors: the used pairs under the final rig, and the
// held-out pairs of the metric step's cross-validation without and with the step.
void NeighbourSection(HtmlDocument* doc, const json& j, const ReportOptions& o) {
  doc->Section("neighbours", "Neighbour-distance errors per pair");
  const std::string unit = j.value("unit", std::string());
  if (!j.contains("neighbour_distances")) {
    doc->Note("The result holds no per-pair neighbour distances (written by an older flexvi).");
    return;
  }
  const json& nd = j.at("neighbour_distances");
  if (nd.contains("reason")) {
    doc->Note("No per-pair neighbour distances: " + nd.at("reason").get<std::string>() + ".");
    return;
  }
  // One x position a pair of the result, in its order.
  std::map<std::string, int> index;
  const json& pairs = j.at("pairs");
  for (size_t k = 0; k < pairs.size(); ++k) index[pairs[k].at("left").get<std::string>()] = static_cast<int>(k);
  std::ostringstream d;
  d.precision(8);
  for (const auto& p : nd.at("pairs")) {
    const auto it = index.find(p.at("left").get<std::string>());
    if (it == index.end()) continue;
    d << it->second << " " << DataLabel(BaseName(p.at("left").get<std::string>())) << " " << DataNumber(p, "mean_error")
      << " " << DataNumber(p, "mean_abs_error") << " NaN NaN\n";
  }
  int held_out = 0;
  const json cv = j.value("metric_cross_validation", json());
  if (cv.is_object())
    for (const auto& f : cv.at("folds"))
      for (const auto& p : f.value("pairs", json::array())) {
        const auto it = index.find(p.at("left").get<std::string>());
        if (it == index.end()) continue;
        ++held_out;
        d << it->second << " " << DataLabel(BaseName(p.at("left").get<std::string>())) << " NaN NaN "
          << DataNumber(p, "bias_without") << " " << DataNumber(p, "bias_with") << "\n";
      }
  const int n = static_cast<int>(pairs.size());
  std::ostringstream gp;
  gp << "set grid ytics\nset ylabel " << GnuplotString("error (" + unit + ")") << "\nset key outside bottom center horizontal\n"
     << "set xrange [-0.6:" << n - 0.4 << "]\nset xtics rotate by 90 right font '," << (n > 60 ? 6 : n > 30 ? 8 : 10)
     << "'\nset style data points\n"
     << "plot 'nd.dat' using 1:3:xtic(2) pt 7 ps 0.7 lc rgb '#4c72b0' title 'calibration pair: mean error', "
        "'' using 1:4 pt 6 ps 0.8 lc rgb '#55a868' title 'calibration pair: mean |error|'";
  if (held_out)
    gp << ", '' using 1:5 pt 4 ps 0.8 lc rgb '#8172b2' title 'held out: mean error without the step', "
          "'' using 1:6 pt 8 ps 0.9 lc rgb '#c44e52' title 'held out: mean error with the step'";
  gp << ", 0 with lines lc rgb '#333333' notitle\n";
  AddFigure(doc, gp.str(), {{"nd.dat", d.str()}},
            "Per pair (left file named): the mean and mean absolute neighbour-distance error of the used pairs under "
            "the final rig" + std::string(held_out ? ", and the mean error of each pair held out in the metric "
                                                     "step's cross-validation, under its fold's rig without and with "
                                                     "the step" : "") + " (" + unit + ")",
            o, 0, n > 40 ? 640 : 540);
  doc->Paragraph(std::to_string(nd.at("pairs").size()) + " used pairs checked, " +
                 NumberCell(nd, "distances", "%.0f") + " neighbour distances: mean error " +
                 NumberCell(nd, "mean_error", "%+.4f") + " " + unit + ", mean |error| " +
                 NumberCell(nd, "mean_abs_error", "%.4f") + " " + unit + ", largest |error| " +
                 NumberCell(nd, "max_abs_error", "%.4f") + " " + unit + "; " + std::to_string(held_out) +
                 " held-out pair checks" + (cv.is_object() ? "" : " (the metric step was not cross-validated)") + ".");
  const json skipped = nd.value("skipped", json::array());
  if (!skipped.empty()) {
    std::vector<std::vector<std::string>> rows;
    for (const auto& s : skipped) rows.push_back({s.get<std::string>()});
    doc->Paragraph("Used pairs not checked (one rigid board pose does not fit both views to 1 px):");
    doc->Table({"pair: reason"}, rows);
  }
  doc->Note(nd.value("definition", std::string()) + ".");
}

}  // namespace

void StereoReport(HtmlDocument* doc, const json& j, const ReportOptions& o) {
  doc->Section("summary", "Summary");
  const json& pairs = j.at("pairs");
  const std::string unit = j.value("unit", std::string());
  const auto t = j.at("T").get<std::vector<double>>();
  doc->Paragraph("RMS reprojection error " + Fmt("%.4f", j.at("rms").get<double>()) + " px over both cameras; " +
                 NumberCell(j, "pairs_used", "%.0f") + " of " + std::to_string(pairs.size()) +
                 " pairs used; baseline " + Fmt("%.3f", std::hypot(t.at(0), t.at(1), t.at(2))) + " " + unit + "; " +
                 NumberCell(j, "corners_rejected", "%.0f") + " corners rejected.");
  for (const auto& w : j.value("warnings", json::array())) doc->Warning(w.get<std::string>());
  if (!j.value("metric_note", std::string()).empty()) doc->Note(j["metric_note"].get<std::string>());

  doc->Section("rig", "The rig");
  std::vector<std::vector<std::string>> rig;
  const json sd = j.contains("std_dev") ? j["std_dev"].value("rig", json()) : json();
  const json cov = j.contains("std_dev_covariance") ? j["std_dev_covariance"].value("rig", json()) : json();
  const json rv = j.value("R_rotation_vector_deg", json());
  const char* axes[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    rig.push_back({std::string("rotation vector ") + axes[k] + " (deg)",
                   rv.is_array() && rv.size() == 3 ? Fmt("%.5f", rv[k].get<double>()) : std::string("not in the result"),
                   sd.is_object() ? Cell(sd["rotation_vector_deg"][k]) : Cell(sd),
                   cov.is_object() ? Cell(cov["rotation_vector_deg"][k]) : Cell(cov)});
  }
  for (int k = 0; k < 3; ++k)
    rig.push_back({std::string("T ") + axes[k] + " (" + unit + ")", Fmt("%.4f", t.at(k)),
                   sd.is_object() ? Cell(sd["T"][k]) : Cell(sd), cov.is_object() ? Cell(cov["T"][k]) : Cell(cov)});
  rig.push_back({"baseline (" + unit + ")", Fmt("%.4f", std::hypot(t.at(0), t.at(1), t.at(2))),
                 sd.is_object() ? Cell(sd["baseline"]) : Cell(sd), cov.is_object() ? Cell(cov["baseline"]) : Cell(cov)});
  doc->Table({"", "value", "std dev (" + TextOr(j, "std_dev_method", "not computed") + ")",
              "std dev (covariance)"},
             rig);
  if (j.contains("focal_scale") && j["focal_scale"].is_number())
    doc->Paragraph("Metric depth step: focal lengths scaled by " + Fmt("%.5f", j["focal_scale"].get<double>()) +
                   (j["metric_bias_before"].is_number()
                        ? "; the calibration pairs' mean neighbour-distance error " +
                              Fmt("%+.4f", j["metric_bias_before"].get<double>()) + " -> " +
                              Fmt("%+.4f", j["metric_bias_after"].get<double>()) + " " + unit
                        : std::string()) +
                   ".");
  if (j.contains("metric_cross_validation") && j["metric_cross_validation"].is_object()) {
    const json& cv = j["metric_cross_validation"];
    std::vector<std::vector<std::string>> rows;
    int k = 0;
    for (const auto& f : cv.at("folds"))
      rows.push_back({std::to_string(++k), NumberCell(f, "test_distances", "%.0f"),
                      NumberCell(f, "bias_without", "%+.4f"), NumberCell(f, "bias_with", "%+.4f"),
                      NumberCell(f, "mae_without", "%.4f"), NumberCell(f, "mae_with", "%.4f"),
                      f.value("note", std::string())});
    rows.push_back({"all", "", NumberCell(cv, "bias_without", "%+.4f"), NumberCell(cv, "bias_with", "%+.4f"),
                    NumberCell(cv, "mae_without", "%.4f"), NumberCell(cv, "mae_with", "%.4f"), ""});
    doc->Paragraph("Neighbour-distance errors of held-out pairs (triangulated neighbouring corners against the "
                   "target's spacing, " + unit + "), without and with the metric depth step:");
    doc->Table({"fold", "distances", "bias without", "bias with", "MAE without", "MAE with", "note"}, rows);
  }

  doc->Section("pairs", "Pairs: reprojection, epipolar and rigid-fit errors");
  std::ostringstream d;
  d.precision(8);
  std::vector<std::vector<std::string>> rows;
  std::vector<bool> marked;
  std::vector<std::string> lefts, rights;
  for (const auto& p : pairs) {
    lefts.push_back(p.at("left").get<std::string>());
    rights.push_back(p.at("right").get<std::string>());
  }
  const std::string lf = CommonFolder(lefts), rf = CommonFolder(rights);
  int k = 0;
  for (const auto& p : pairs) {
    const bool used = p.value("used", true);
    d << k++ << " " << DataLabel(BaseName(p.at("left").get<std::string>())) << " " << DataNumber(p, "left_rms_px")
      << " " << DataNumber(p, "right_rms_px") << " " << DataNumber(p, "epipolar_rms_px") << " "
      << DataNumber(p, "rigid_rms_px") << " " << (used ? 1 : 0) << "\n";
    rows.push_back({Shorten(p.at("left").get<std::string>(), lf), Shorten(p.at("right").get<std::string>(), rf), used ? "yes" : "no",
                    NumberCell(p, "left_rms_px", "%.4f"), NumberCell(p, "right_rms_px", "%.4f"),
                    NumberCell(p, "epipolar_rms_px", "%.4f"), NumberCell(p, "rigid_rms_px", "%.4f"),
                    p.value("right_renumbered", false) ? "yes" : "", p.value("reason", std::string())});
    marked.push_back(!used);
  }
  const int n = static_cast<int>(pairs.size());
  std::ostringstream gp;
  gp << "set grid ytics\nset ylabel 'RMS (px)'\nset logscale y\nset key outside bottom center horizontal\n"
     << "set xrange [-0.6:" << n - 0.4 << "]\n"
     << "set xtics rotate by 90 right font '," << (n > 60 ? 6 : n > 30 ? 8 : 10) << "'\n"
     << "plot 'pairs.dat' using 1:($7 == 1 ? $3 : NaN):xtic(2) with points pt 7 ps 0.6 lc rgb '#4c72b0' title "
        "'left reprojection', '' using 1:($7 == 1 ? $4 : NaN) with points pt 7 ps 0.6 lc rgb '#55a868' title "
        "'right reprojection', '' using 1:5 with points pt 6 ps 0.8 lc rgb '#8172b2' title 'epipolar', "
        "'' using 1:($7 == 1 ? $6 : NaN) with points pt 2 ps 0.8 lc rgb '#333333' title 'rigid board fit', "
        "'' using 1:($7 == 0 ? $6 : NaN) with points pt 9 ps 1.3 lc rgb '#c44e52' title 'rigid fit, pair rejected'\n";
  AddFigure(doc, gp.str(), {{"pairs.dat", d.str()}},
            "Per pair (left file named): reprojection errors of the used pairs, and the epipolar and rigid-board "
            "errors that decide whether a pair is used; red triangles: rejected pairs (log scale)",
            o, 0, n > 40 ? 640 : 540);
  if (!lf.empty()) doc->Paragraph("Left images in " + lf + "/, right images in " + (rf.empty() ? "their folders" : rf + "/") + ":");
  doc->Table({"left", "right", "used", "left RMS (px)", "right RMS (px)", "epipolar RMS (px)", "rigid RMS (px)",
              "right renumbered", "why rejected"},
             rows, marked);
  if (j.contains("unmatched_images") && !j["unmatched_images"].empty()) {
    std::vector<std::vector<std::string>> u;
    for (const auto& f : j["unmatched_images"]) u.push_back({f.get<std::string>()});
    doc->Paragraph("Images without a partner:");
    doc->Table({"image"}, u);
  }

  NeighbourSection(doc, j, o);
  if (!j.contains("report_cameras")) {
    doc->Note("The result holds no per-camera data (written by an older flexvi).");
    return;
  }
  RectifiedPairSection(doc, j, o);
  // One colour scale for both cameras' uncertainty maps.
  const double top = std::max(UncertaintyTop(j["report_cameras"].at("left")), UncertaintyTop(j["report_cameras"].at("right")));
  for (const std::string side : {"left", "right"}) {
    json cam = j["report_cameras"].at(side);
    CameraSections(doc, cam, side + "-", side == "left" ? "Left camera: " : "Right camera: ", o, top);
  }
  doc->Note("Per camera, the residuals are the joint solve's: each pair's board pose (shared by both cameras "
            "through the rig) and the bow; the corners it rejected are listed per camera.");
}

}  // namespace report_internal
}  // namespace flexvi
