#include "flexvi/report/report.h"

#include <algorithm>
#include <cmath>
#include <sstream>


#include <opencv2/imgcodecs.hpp>  // the IMREAD_/IMWRITE_ flags only (image/image_codec.h decodes and encodes)
#include <opencv2/imgproc.hpp>

#include "flexvi/calib/board_extent.h"
#include "flexvi/image/image_codec.h"
#include "flexvi/core/error.h"
#include "flexvi/core/text.h"
#include "flexvi/report/figures.h"
#include "flexvi/report/report_internal.h"
#include "flexvi/report/result_schema.h"

namespace flexvi {

namespace report_internal {

std::string DataLabel(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    out += c == '"' ? '\'' : (u < 0x20 || u == 0x7f) ? '?' : c;
  }
  return out + "\"";
}

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string CommonFolder(const std::vector<std::string>& paths) {
  std::string folder;
  for (size_t i = 0; i < paths.size(); ++i) {
    const size_t slash = paths[i].find_last_of('/');
    const std::string f = slash == std::string::npos ? "" : paths[i].substr(0, slash);
    if (i == 0) folder = f;
    else if (f != folder) return "";
  }
  return folder;
}

std::string Shorten(const std::string& path, const std::string& folder) {
  return !folder.empty() && path.rfind(folder + "/", 0) == 0 ? path.substr(folder.size() + 1) : path;
}

std::string ImageAxes(int width, int height) {
  std::ostringstream s;
  s << "set xrange [0:" << width << "]\nset yrange [" << height << ":0]\nset size ratio -1\n"
    << "set xlabel 'x (px)'\nset ylabel 'y (px)'\nset grid front\nset key outside bottom center horizontal\n";
  return s.str();
}

Eigen::MatrixXd MatrixFromJson(const json& j) {
  Require(j.is_array() && !j.empty() && j[0].is_array(), "a matrix in the result is not a list of rows");
  Eigen::MatrixXd m(j.size(), j[0].size());
  for (size_t r = 0; r < j.size(); ++r) {
    Require(j[r].size() == j[0].size(), "a matrix in the result has rows of different lengths");
    for (size_t c = 0; c < j[r].size(); ++c) m(r, c) = j[r][c].get<double>();
  }
  return m;
}

Camera CameraFromJson(const json& j, const std::string& matrix_key, const std::string& distortion_key) {
  const Eigen::MatrixXd k = MatrixFromJson(j.at(matrix_key));
  Require(k.rows() == 3 && k.cols() == 3, "the camera matrix in the result is not 3 x 3");
  const std::vector<double> d = j.at(distortion_key).get<std::vector<double>>();
  const int w = j.at("image_width").get<int>(), h = j.at("image_height").get<int>();
  Require(w > 0 && h > 0 && w <= 100000 && h <= 100000, "the result's image size is not plausible");
  Require(d.size() == 5 || d.size() == 8, "the result's distortion has " + std::to_string(d.size()) +
                                              " coefficients (5 or 8 expected)");
  return Camera::FromOpenCV(w, h, k, d);
}

std::string Cell(const json& v, const char* format) {
  if (v.is_number()) return Fmt(format, v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_null()) return "-";
  if (v.is_array()) {
    std::string out;
    for (const auto& e : v) out += (out.empty() ? "" : ", ") + Cell(e, format);
    return out;
  }
  return v.dump();
}

std::string NumberCell(const json& o, const std::string& key, const char* format) {
  if (!o.is_object() || !o.contains(key)) return "not in the result";
  const json& v = o.at(key);
  if (v.is_number()) return Fmt(format, v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  if (v.is_null()) return "not computed";
  return Cell(v, format);
}

std::string TextOr(const json& o, const std::string& key, const std::string& fallback) {
  return o.is_object() && o.contains(key) && o.at(key).is_string() ? o.at(key).get<std::string>() : fallback;
}

std::string FiniteOr(const char* format, double value, const std::string& none) {
  return std::isfinite(value) ? Fmt(format, value) : none;
}

std::string DataNumber(const json& o, const std::string& key) {
  if (!o.is_object() || !o.contains(key) || !o.at(key).is_number()) return "NaN";
  return Fmt("%.9g", o.at(key).get<double>());
}

std::string Base64(const std::vector<unsigned char>& bytes) {
  static const char* const kTable = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned v = (bytes[i] << 16) | (i + 1 < bytes.size() ? bytes[i + 1] << 8 : 0) |
                       (i + 2 < bytes.size() ? bytes[i + 2] : 0);
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kTable[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kTable[v & 63] : '=';
  }
  return out;
}

void AddFigure(HtmlDocument* doc, const std::string& commands, const std::map<std::string, std::string>& data,
               const std::string& caption, const ReportOptions& o, int width, int height) {
  if (!o.figures) {
    doc->Note("Figure not drawn (" + caption + "): figures are off.");
    return;
  }
  PlotOptions p = o.plot;
  if (width > 0) p.width = width;
  if (height > 0) p.height = height;
  doc->Raw(Plot(commands, data, caption, p).html);
}

namespace {

struct Corner {
  double u, v, du, dv;
};

std::vector<Corner> Corners(const json& views) {
  std::vector<Corner> out;
  for (const auto& v : views)
    if (v.contains("corners"))
      for (const auto& c : v.at("corners")) out.push_back({c[0].get<double>(), c[1].get<double>(), c[2].get<double>(), c[3].get<double>()});
  return out;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

void ViewsSection(HtmlDocument* doc, const json& cam, const std::string& id, const std::string& hp,
                  const ReportOptions& o) {
  doc->Section(id + "views", hp + "Reprojection error per view");
  const json& views = cam.at("views_used");
  std::vector<size_t> order(views.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return views[a].at("rms_px").get<double>() > views[b].at("rms_px").get<double>();
  });
  std::vector<double> rms;
  for (const auto& v : views) rms.push_back(v.at("rms_px").get<double>());
  const double median = Percentile(rms, 0.5);
  std::ostringstream data;
  data.precision(9);
  int flagged = 0;
  for (size_t k = 0; k < order.size(); ++k) {
    const json& v = views[order[k]];
    const bool f = v.value("flagged", false);
    flagged += f;
    data << k << " " << DataLabel(BaseName(v.at("file").get<std::string>())) << " " << v.at("rms_px").get<double>()
         << " " << (f ? 0xc44e52 : 0x4c72b0) << "\n";
  }
  const int n = static_cast<int>(views.size());
  std::ostringstream gp;
  gp << "set style fill solid 0.8 border -1\nset boxwidth 0.8\nset grid ytics\nset ylabel 'RMS (px)'\n"
     << "set xtics rotate by 90 right font '," << (n > 60 ? 6 : n > 30 ? 8 : 10) << "'\n"
     << "set xrange [-0.6:" << n - 0.4 << "]\nset yrange [0:*]\nset key top right\n"
     << "plot 'views.dat' using 1:3:4:xtic(2) with boxes lc rgb variable title 'view RMS (red: flagged)', "
     << median << " with lines lw 2 dt 2 lc rgb '#333333' title 'median'";
  if (!rms.empty() && *std::max_element(rms.begin(), rms.end()) > 0.6 * median * o.flag_view_factor)
    gp << ", " << median * o.flag_view_factor << " with lines lw 1 dt 3 lc rgb '#c44e52' title "
       << GnuplotString(Fmt("%.3g x median", o.flag_view_factor));
  gp << "\n";
  AddFigure(doc, gp.str(), {{"views.dat", data.str()}},
            "RMS reprojection error of each view, worst first; red bars are flagged views", o, 0,
            n > 40 ? 620 : 520);
  if (flagged) doc->Warning(std::to_string(flagged) + " view(s) flagged (marked in the table).");
  std::vector<std::string> files;
  for (const auto& v : views) files.push_back(v.at("file").get<std::string>());
  const std::string folder = CommonFolder(files);
  if (!folder.empty()) doc->Paragraph("Images in " + folder + "/:");
  std::vector<std::vector<std::string>> rows;
  std::vector<bool> marked;
  for (size_t i : order) {
    const json& v = views[i];
    rows.push_back({Shorten(v.at("file").get<std::string>(), folder), Fmt("%.4f", v.at("rms_px").get<double>()),
                    NumberCell(v, "points_used", "%.0f"), NumberCell(v, "points_rejected", "%.0f"),
                    v.value("flag_reason", std::string())});
    marked.push_back(v.value("flagged", false));
  }
  doc->Table({"view (worst first)", "RMS (px)", "corners used", "corners rejected", "flagged because"}, rows, marked);
  if (cam.contains("views_rejected") && !cam.at("views_rejected").empty()) {
    std::vector<std::vector<std::string>> skipped;
    for (const auto& s : cam.at("views_rejected"))
      skipped.push_back({s.at("file").get<std::string>(), s.value("reason", std::string())});
    doc->Paragraph("Images not used (target not found):");
    doc->Table({"image", "reason"}, skipped);
  }
}

// The worst views over their images, as MATLAB's calibrator shows a view: the detected
// corners, where the calibration projects them, and the error vectors magnified; where an
// image cannot be read (moved since, or the report drawn elsewhere) a note says so.
void WorstViewsSection(HtmlDocument* doc, const json& cam, const std::string& id, const std::string& hp,
                       const ReportOptions& o) {
  constexpr int kViews = 3;
  doc->Section(id + "worst-views", hp + "The worst views over their images");
  const json& views = cam.at("views_used");
  std::vector<size_t> order(views.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return views[a].at("rms_px").get<double>() > views[b].at("rms_px").get<double>();
  });
  if (order.empty()) {
    doc->Note("No view was used.");
    return;
  }
  const int w = cam.at("image_width").get<int>(), h = cam.at("image_height").get<int>();
  for (size_t k = 0; k < order.size() && k < static_cast<size_t>(kViews); ++k) {
    const json& v = views[order[k]];
    const std::string file = v.at("file").get<std::string>();
    const std::string name = BaseName(file) + " (RMS " + Fmt("%.3f", v.at("rms_px").get<double>()) + " px)";
    if (!v.contains("corners") || v["corners"].empty()) {
      doc->Note(name + ": the result holds no corners of this view.");
      continue;
    }
    if (!o.read_images) {
      doc->Note(name + ": images are not read for this report, so the view is not shown over its image.");
      continue;
    }
    cv::Mat image;
    try {
      image = ReadImage(file, cv::IMREAD_GRAYSCALE);
    } catch (const Error& e) {
      doc->Note(name + ": the image could not be read, so the view is not shown over it (" + e.what() + ").");
      continue;
    }
    if (image.cols != w || image.rows != h) {
      doc->Note(name + ": the image is " + std::to_string(image.cols) + " x " + std::to_string(image.rows) +
                " px, not the calibration's " + std::to_string(w) + " x " + std::to_string(h) + ": not shown.");
      continue;
    }
    const double s = std::min(1.0, 1000.0 / w);  // display scale
    cv::Mat shown;
    cv::resize(image, shown, cv::Size(), s, s, cv::INTER_AREA);
    cv::cvtColor(shown, shown, cv::COLOR_GRAY2BGR);
    shown = shown * 0.75 + cv::Scalar(48, 48, 48);  // paler, so that the marks stand out
    double largest = 0;
    for (const auto& c : v["corners"]) largest = std::max(largest, std::hypot(c[2].get<double>(), c[3].get<double>()));
    // Magnified so that the largest error spans about 40 display px: 1, 2 or 5 times a power of ten.
    double magnify = 1;
    if (largest > 0) {
      const double want = 40 / (largest * s);
      for (double m = 1; m <= 1e6; m *= 10)
        for (double f : {1.0, 2.0, 5.0})
          if (f * m <= want) magnify = std::max(magnify, f * m);
    }
    const auto at = [&](double x, double y) { return cv::Point2d(x * s, y * s); };
    const int shift = 4;  // sub-pixel drawing
    const auto fixed = [&](const cv::Point2d& p) { return cv::Point(cvRound(p.x * 16), cvRound(p.y * 16)); };
    for (const auto& c : v["corners"]) {
      const double x = c[0].get<double>(), y = c[1].get<double>(), dx = c[2].get<double>(), dy = c[3].get<double>();
      cv::line(shown, fixed(at(x, y)), fixed(at(x + magnify * dx, y + magnify * dy)), cv::Scalar(40, 40, 220), 2,
               cv::LINE_AA, shift);
      cv::circle(shown, fixed(at(x, y)), 5 * 16, cv::Scalar(40, 190, 40), 2, cv::LINE_AA, shift);
      const cv::Point2d q = at(x + dx, y + dy);
      cv::line(shown, fixed(q + cv::Point2d(-3, -3)), fixed(q + cv::Point2d(3, 3)), cv::Scalar(180, 60, 30), 1, cv::LINE_AA, shift);
      cv::line(shown, fixed(q + cv::Point2d(-3, 3)), fixed(q + cv::Point2d(3, -3)), cv::Scalar(180, 60, 30), 1, cv::LINE_AA, shift);
    }
    int rejected = 0;
    for (const auto& r : cam.value("rejected_corners", json::array()))
      if (r.at("file") == v.at("file") && r.contains("pixel")) {
        ++rejected;
        cv::circle(shown, fixed(at(r["pixel"][0].get<double>(), r["pixel"][1].get<double>())), 8 * 16,
                   cv::Scalar(200, 0, 200), 2, cv::LINE_AA, shift);
      }
    std::vector<unsigned char> jpeg;
    EncodeImage(".jpg", shown, &jpeg, {cv::IMWRITE_JPEG_QUALITY, 85});
    doc->Raw("<figure><img style=\"max-width:100%\" alt=\"view over its image\" src=\"data:image/jpeg;base64," +
             Base64(jpeg) + "\"><figcaption>" +
             HtmlEscape(name + ", worst " + std::to_string(k + 1) + " of " + std::to_string(views.size()) +
                        ": green circles the detected corners, blue crosses where the calibration projects them, "
                        "red lines the error (projected minus detected) magnified " + Fmt("%.0f", magnify) +
                        " times (largest " + Fmt("%.3f", largest) + " px)" +
                        (rejected ? "; magenta rings: " + std::to_string(rejected) + " rejected corner(s)" : "")) +
             "</figcaption></figure>\n");
  }
}

void ResidualSections(HtmlDocument* doc, const json& cam, const std::string& id, const std::string& hp,
                      const ReportOptions& o) {
  const int w = cam.at("image_width").get<int>(), h = cam.at("image_height").get<int>();
  const std::vector<Corner> corners = Corners(cam.at("views_used"));
  doc->Section(id + "residuals", hp + "Residuals over the image");
  if (corners.empty()) {
    doc->Note("The result holds no corner residuals (written by an older flexvi): run the calibration again.");
    return;
  }
  std::vector<double> mags;
  for (const auto& c : corners) mags.push_back(std::hypot(c.du, c.dv));
  const double p95 = std::max(1e-9, Percentile(mags, 0.95));
  const double scale = 0.02 * w / p95;
  std::ostringstream vec;
  vec.precision(8);
  for (const auto& c : corners) vec << c.u << " " << c.v << " " << c.du * scale << " " << c.dv * scale << "\n";
  std::ostringstream gp;
  gp << ImageAxes(w, h)
     << "plot 'res.dat' using 1:2:3:4 with vectors head size 3,20 filled lc rgb '#4c72b0' title "
     << GnuplotString(Fmt("residual (predicted - observed) x %.0f", scale)) << "\n";
  AddFigure(doc, gp.str(), {{"res.dat", vec.str()}},
            "Residual vectors of the corners used, magnified " + Fmt("%.0f", scale) + " times (95% are shorter than " +
                Fmt("%.3f", p95) + " px); systematic patterns mean a model error, not noise",
            o);
  const int cols = o.grid_columns, rows = std::clamp(static_cast<int>(std::lround(cols * double(h) / w)), 1, 10 * cols);
  std::vector<double> sum(cols * rows, 0);
  std::vector<int> count(cols * rows, 0);
  for (size_t i = 0; i < corners.size(); ++i) {
    const int c = std::clamp(static_cast<int>(corners[i].u / w * cols), 0, cols - 1);
    const int r = std::clamp(static_cast<int>(corners[i].v / h * rows), 0, rows - 1);
    sum[r * cols + c] += mags[i] * mags[i];
    count[r * cols + c]++;
  }
  std::ostringstream heat;
  heat.precision(8);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (count[r * cols + c])
        heat << (c + 0.5) * w / cols << " " << (r + 0.5) * h / rows << " " << 0.5 * w / cols << " " << 0.5 * h / rows
             << " " << std::sqrt(sum[r * cols + c] / count[r * cols + c]) << "\n";
  std::ostringstream gh;
  gh << ImageAxes(w, h) << "set palette defined (0 '#fff7bc', 0.5 '#fe9929', 1 '#8c2d04')\nset cblabel 'RMS (px)'\n"
     << "set cbrange [0:*]\nplot 'heat.dat' using 1:2:3:4:5 with boxxyerror fs solid 1.0 noborder lc palette notitle\n";
  AddFigure(doc, gh.str(), {{"heat.dat", heat.str()}},
            "RMS residual of the corners in each cell (" + std::to_string(cols) + " x " + std::to_string(rows) +
                " cells; blank: no corner)",
            o);

  doc->Section(id + "coverage", hp + "Corner coverage");
  const int gc = 10, gr = 10;
  std::vector<int> cell(gc * gr, 0);
  std::ostringstream pts, empty;
  pts.precision(8);
  for (const auto& c : corners) {
    pts << c.u << " " << c.v << "\n";
    cell[std::clamp(static_cast<int>(c.v / h * gr), 0, gr - 1) * gc +
         std::clamp(static_cast<int>(c.u / w * gc), 0, gc - 1)]++;
  }
  int empty_cells = 0;
  for (int r = 0; r < gr; ++r)
    for (int c = 0; c < gc; ++c)
      if (!cell[r * gc + c]) {
        ++empty_cells;
        empty << (c + 0.5) * w / gc << " " << (r + 0.5) * h / gr << " " << 0.5 * w / gc << " " << 0.5 * h / gr << "\n";
      }
  std::ostringstream gc2;
  gc2 << ImageAxes(w, h) << "plot ";
  if (empty_cells)
    gc2 << "'empty.dat' using 1:2:3:4 with boxxyerror fs transparent solid 0.35 noborder lc rgb '#c44e52' "
           "title 'no corner in this cell', ";
  gc2 << "'pts.dat' using 1:2 with points pt 7 ps 0.25 lc rgb '#4c72b0' title 'corners used'\n";
  std::map<std::string, std::string> data = {{"pts.dat", pts.str()}};
  if (empty_cells) data["empty.dat"] = empty.str();
  AddFigure(doc, gc2.str(), data,
            "Corners of all views over the image; red: cells of a 10 x 10 grid without a corner, where the "
            "model is extrapolated",
            o);
  doc->Paragraph(std::to_string(100 - empty_cells) + "% of the 10 x 10 cells hold a corner.");
  if (cam.contains("coverage") && cam.at("coverage").contains("warnings"))
    for (const auto& wtext : cam.at("coverage").at("warnings")) doc->Warning(wtext.get<std::string>());
}

// Contour levels of the 1-2-5 sequence inside (lo, hi], or of the 1-10 one when that
// gives more than `count`.
std::vector<double> NiceLevels(double lo, double hi, int count) {
  std::vector<double> levels;
  if (!(hi > 0) || !std::isfinite(hi)) return levels;
  lo = std::max(lo, hi * 1e-6);
  for (const std::vector<double>& mantissas : {std::vector<double>{1, 2, 5}, std::vector<double>{1}}) {
    levels.clear();
    for (double decade = std::pow(10.0, std::floor(std::log10(lo))); decade <= hi; decade *= 10)
      for (double m : mantissas)
        if (m * decade > lo && m * decade <= hi) levels.push_back(m * decade);
    if (static_cast<int>(levels.size()) <= count) break;
  }
  return levels;
}

// gnuplot commands writing the contour lines of the grid file `grid` (x y z, a block per
// row) at `levels` into the file `table`, and the plot elements drawing them labelled.
std::string ContourTable(const std::string& grid, const std::string& table, const std::vector<double>& levels) {
  if (levels.empty()) return "";
  std::ostringstream s;
  s << "set table '" << table << "'\nset contour base\nset cntrparam levels discrete ";
  for (size_t i = 0; i < levels.size(); ++i) s << (i ? "," : "") << levels[i];
  s << "\nunset surface\nsplot '" << grid << "' using 1:2:3 with lines notitle\nunset table\nunset contour\n"
    << "set surface\nset style textbox opaque noborder margins 1,1\n";
  return s.str();
}
std::string ContourPlot(const std::string& table, const char* colour) {
  return std::string(", '") + table + "' using 1:2 with lines lw 1.2 lc rgb '" + colour + "' notitle, '" + table +
         "' using 1:2:(sprintf('%g', $3)) every ::6::6 with labels boxed font ',9' textcolor rgb '" + colour +
         "' notitle";
}

}  // namespace

double UncertaintyTop(const json& cam) {
  double top = 0;
  if (!cam.contains("projection_uncertainty") || !cam["projection_uncertainty"].value("computed", false)) return 0;
  for (const auto& m : cam["projection_uncertainty"].value("maps", json::array()))
    for (const auto& row : m.at("std_dev_px"))
      for (const auto& v : row)
        if (v.is_number()) top = std::max(top, v.get<double>());
  return top;
}

namespace {

// The projection uncertainty maps the calibration computed (calib/projection_uncertainty.h),
// one figure a distance, all on one colour scale up to `top` px (the page's largest cell),
// with contour lines and the corners the calibration used: uncertainty grows away from
// the data. Absent with the reason when they were not computed.
void UncertaintySection(HtmlDocument* doc, const json& cam, const Camera& camera, const std::string& id,
                        const std::string& hp, const ReportOptions& o, double top) {
  doc->Section(id + "uncertainty", hp + "Projection uncertainty over the image");
  if (!cam.contains("projection_uncertainty")) {
    doc->Note("The result holds no projection uncertainty (written by an older flexvi): run the calibration again.");
    return;
  }
  const json& pu = cam.at("projection_uncertainty");
  if (!pu.at("computed").get<bool>()) {
    doc->Note("The projection uncertainty was not computed: " + pu.at("reason").get<std::string>() + ".");
    return;
  }
  const std::string unit = cam.value("unit", std::string());
  const int w = camera.width(), h = camera.height();
  const std::string method = pu.at("method").get<std::string>();
  const std::string method_name = method.substr(0, method.find(':'));  // "bootstrap over views"
  if (!(top > 0)) top = UncertaintyTop(cam);
  const double scale_top = top > 0 ? top : 1;
  const std::vector<double> levels = NiceLevels(0.02 * scale_top, scale_top, 7);
  std::ostringstream corners;
  corners.precision(7);
  for (const auto& c : Corners(cam.at("views_used"))) corners << c.u << " " << c.v << "\n";
  std::vector<std::vector<std::string>> rows;
  for (const auto& m : pu.at("maps")) {
    const bool inf = m.at("at_infinity").get<bool>();
    const std::string where =
        inf ? std::string("points at infinity")
            : "points " + Fmt("%.4g", m.at("distance").get<double>()) + " " + unit + " from the camera (" +
                  m.at("label").get<std::string>() + ")";
    const int cols = m.at("cols").get<int>(), nrows = m.at("rows").get<int>();
    const json& g = m.at("std_dev_px");
    std::ostringstream u, grid;
    u.precision(8);
    grid.precision(8);
    double lo = 1e300, hi = 0;
    int missing = 0;
    for (int r = 0; r < nrows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const double x = (c + 0.5) * w / cols, y = (r + 0.5) * h / nrows;
        if (g[r][c].is_null()) {
          ++missing;
          grid << x << " " << y << " NaN\n";
          continue;
        }
        const double v = g[r][c].get<double>();
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        u << x << " " << y << " " << 0.5 * w / cols << " " << 0.5 * h / nrows << " " << v << "\n";
        grid << x << " " << y << " " << v << "\n";
      }
      grid << "\n";
    }
    const json& centre = g[nrows / 2][cols / 2];
    if (missing == cols * nrows) {
      doc->Note("No cell of the map for " + where + " could be computed (no pixel unprojects).");
      continue;
    }
    std::ostringstream gu;
    gu << ContourTable("grid.dat", "cont.dat", nrows > 1 && cols > 1 ? levels : std::vector<double>{})
       << ImageAxes(w, h) << "set palette defined (0 '#f7fcf5', 0.5 '#a1d99b', 1 '#31a354')\n"
       << "set cblabel 'std dev (px)'\nset cbrange [0:" << scale_top << "]\n"
       << "plot 'unc.dat' using 1:2:3:4:5 with boxxyerror fs solid 1.0 noborder lc palette notitle, "
       << "'corners.dat' using 1:2 with points pt 7 ps 0.25 lc rgb '#c44e52' title 'corners used'"
       << (nrows > 1 && cols > 1 && !levels.empty() ? ContourPlot("cont.dat", "#1a1a1a") : "") << "\n";
    AddFigure(doc, gu.str(), {{"unc.dat", u.str()}, {"grid.dat", grid.str()}, {"corners.dat", corners.str()}},
              "Worst-direction standard deviation of the projection of " + where + ", " + std::to_string(cols) +
                  " x " + std::to_string(nrows) + " cells, by the " + method_name +
                  "; contour lines in px, red dots: the corners the calibration used; every map of this page on "
                  "one colour scale (0 to " + Fmt("%.3g", scale_top) + " px)" +
                  (missing ? " (blank: the pixel does not unproject)" : ""),
              o, 0, 520);
    rows.push_back({inf ? "infinity" : Fmt("%.4g", m.at("distance").get<double>()) + " " + unit,
                    m.at("label").get<std::string>(), Fmt("%.4f", lo), Fmt("%.4f", hi),
                    centre.is_null() ? "- (does not unproject)" : Fmt("%.4f", centre.get<double>())});
  }
  doc->Table({"distance", "which", "least std dev (px)", "largest (px)", "at the centre (px)"}, rows);
  doc->Note("How: " + pu.at("method").get<std::string>() + ". As mrcal's show-projection-uncertainty: the camera "
            "frame is known only through the boards, so the point at the given distance along each cell's ray is "
            "carried into every board's frame, back through a perturbed calibration's board poses (their mean) "
            "and projected through its intrinsics; at infinity only the boards' rotations carry the ray. A camera's "
            "maps are checked against the spread over independent noise draws of a synthetic set "
            "(calib/projection_uncertainty_test.cc: the covariance's within 13% in every cell, the bootstrap's "
            "within 12% on average and 0.72-1.37 by cell); a rig's use the same code on its resamples.");
}

// The distortion field: how far the lens moves a point (colour and labelled contour lines,
// px) and where to (arrows of one length, dark on the light map, so that the direction
// reads also in the centre, where the shift is a fraction of a pixel).
void DistortionSection(HtmlDocument* doc, const Camera& camera, const std::string& id, const std::string& hp,
                       const ReportOptions& o) {
  const int w = camera.width(), h = camera.height();
  const int cols = o.grid_columns, rows = std::clamp(static_cast<int>(std::lround(cols * double(h) / w)), 1, 10 * cols);
  doc->Section(id + "distortion", hp + "Distortion field");
  // The magnitude on a finer grid than the arrows, for smooth colour and contours.
  const int fc = 2 * cols, fr = 2 * rows;
  std::ostringstream grid, arrows;
  grid.precision(8);
  arrows.precision(8);
  double max_shift = 0, centre_shift = NAN;
  const auto shift_at = [&](const Eigen::Vector2d& pixel, Eigen::Vector2d* d) {
    try {
      const Eigen::Vector2d xy = camera.Unproject(pixel);
      *d = pixel - Eigen::Vector2d(camera.fx() * xy.x() + camera.cx(), camera.fy() * xy.y() + camera.cy());
      return d->allFinite();  // a model that does not unproject there: no value
    } catch (const Error&) {
      return false;
    }
  };
  for (int r = 0; r < fr; ++r) {
    for (int c = 0; c < fc; ++c) {
      const Eigen::Vector2d pixel((c + 0.5) * w / fc, (r + 0.5) * h / fr);  // cell centres: the image fills the axes
      Eigen::Vector2d d;
      const bool ok = shift_at(pixel, &d);
      if (ok) max_shift = std::max(max_shift, d.norm());
      grid << pixel.x() << " " << pixel.y() << " " << (ok ? Fmt("%.6g", d.norm()) : "NaN") << "\n";
    }
    grid << "\n";
  }
  {
    Eigen::Vector2d d;
    if (shift_at(Eigen::Vector2d(camera.cx(), camera.cy()) + Eigen::Vector2d(0.25 * w, 0), &d)) centre_shift = d.norm();
    for (const Eigen::Vector2d& corner : {Eigen::Vector2d(0, 0), Eigen::Vector2d(w, 0), Eigen::Vector2d(0, h),
                                          Eigen::Vector2d(w, h)})  // the largest is in a corner, off the cell centres
      if (shift_at(corner, &d)) max_shift = std::max(max_shift, d.norm());
  }
  const double arrow = 0.7 * std::min(double(w) / cols, double(h) / rows);
  for (int r = 0; r <= rows; ++r)
    for (int c = 0; c <= cols; ++c) {
      const Eigen::Vector2d pixel(double(c) * w / cols, double(r) * h / rows);
      Eigen::Vector2d d;
      if (!shift_at(pixel, &d) || d.norm() < 1e-3) continue;  // no direction to show
      const Eigen::Vector2d a = d / d.norm() * arrow;
      arrows << pixel.x() - 0.5 * a.x() << " " << pixel.y() - 0.5 * a.y() << " " << a.x() << " " << a.y() << "\n";
    }
  const std::vector<double> levels = NiceLevels(0.015 * max_shift, max_shift, 7);  // none in the crowded centre
  const double cb_top = max_shift > 0 ? max_shift : 1;
  std::ostringstream gd;
  gd << ContourTable("grid.dat", "cont.dat", levels) << ImageAxes(w, h)
     << "set palette defined (0 '#ffffff', 0.35 '#fdd49e', 0.7 '#fc8d59', 1 '#d7301f')\n"
     << "set cblabel 'shift (px)'\nset cbrange [0:" << cb_top << "]\n"
     << "set label 1 '+' at " << camera.cx() << "," << camera.cy()
     << " center front font ',16' textcolor rgb '#000000'\n"
     << "plot 'grid.dat' using 1:2:3 with image notitle, "
     << "'arrows.dat' using 1:2:3:4 with vectors head size " << 0.3 * arrow << ",25 filled lw 1.5 lc rgb '#08306b' "
     << "title 'direction the lens moves a point (one length)'" << (levels.empty() ? "" : ContourPlot("cont.dat", "#3a3a3a"))
     << "\n";
  AddFigure(doc, gd.str(), {{"grid.dat", grid.str()}, {"arrows.dat", arrows.str()}},
            "Distortion: how far the model moves a point from its pinhole projection (colour and contour lines, px) "
            "and in which direction (arrows, all one length); + marks the principal point. Largest shift " +
                Fmt("%.1f", max_shift) + " px" +
                (std::isfinite(centre_shift) ? ", " + Fmt("%.2f", centre_shift) + " px a quarter of the width "
                                               "right of the principal point" : std::string()),
            o);
}

void ModelSections(HtmlDocument* doc, const json& cam, const std::string& id, const std::string& hp,
                   const ReportOptions& o, double uncertainty_top) {
  const Camera camera = CameraFromJson(cam);
  DistortionSection(doc, camera, id, hp, o);
  UncertaintySection(doc, cam, camera, id, hp, o, uncertainty_top);
}

void RejectedAndPoses(HtmlDocument* doc, const json& cam, const std::string& id, const std::string& hp,
                      const ReportOptions& o) {
  const int w = cam.at("image_width").get<int>(), h = cam.at("image_height").get<int>();
  doc->Section(id + "rejected", hp + "Rejected corners");
  const json rejected = cam.value("rejected_corners", json::array());
  if (rejected.empty()) {
    doc->Paragraph("No corner was rejected.");
  } else {
    std::ostringstream d;
    d.precision(8);
    bool have_pixels = false;
    std::vector<std::vector<std::string>> rows;
    for (const auto& c : rejected) {
      std::string where = "-";
      if (c.contains("pixel")) {
        have_pixels = true;
        d << c["pixel"][0].get<double>() << " " << c["pixel"][1].get<double>() << "\n";
        where = Fmt("%.1f", c["pixel"][0].get<double>()) + ", " + Fmt("%.1f", c["pixel"][1].get<double>());
      }
      rows.push_back({BaseName(c.at("file").get<std::string>()), std::to_string(c.at("point").get<int>()), where,
                      Fmt("%.3f", c.at("residual_px").get<double>())});
    }
    if (have_pixels) {
      std::ostringstream g;
      g << ImageAxes(w, h) << "plot 'rej.dat' using 1:2 with points pt 6 ps 1.5 lw 2 lc rgb '#c44e52' title "
        << "'rejected corner'\n";
      AddFigure(doc, g.str(), {{"rej.dat", d.str()}}, "Where the rejected corners are in the image", o, 0, 480);
    }
    doc->Table({"view", "corner", "pixel", "residual (px)"}, rows);
  }

  doc->Section(id + "poses", hp + "Board poses");
  const json& views = cam.at("views_used");
  if (!cam.contains("target_extent") || views.empty() || !views[0].contains("T_camera_target")) {
    doc->Note("The result holds no board poses (written by an older flexvi).");
    return;
  }
  const auto e = cam.at("target_extent").get<std::vector<double>>();
  Require(e.size() == 4, "target_extent must hold 4 numbers");
  const std::vector<Eigen::Vector3d> outline = {{e[0], e[2], 0}, {e[1], e[2], 0}, {e[1], e[3], 0}, {e[0], e[3], 0},
                                                {e[0], e[2], 0}};
  std::ostringstream d;
  d.precision(8);
  double depth = 0;
  for (const auto& v : views) {
    const auto rv = v.at("T_camera_target").at("rotation_vector").get<std::vector<double>>();
    const auto t = v.at("T_camera_target").at("translation").get<std::vector<double>>();
    const Rigid3 T = Rigid3::FromAxisAngle(Eigen::Vector3d(rv.at(0), rv.at(1), rv.at(2)),
                                           Eigen::Vector3d(t.at(0), t.at(1), t.at(2)));
    for (const auto& p : outline) {
      const Eigen::Vector3d q = T * p;
      depth = std::max(depth, q.z());
      d << q.x() << " " << q.z() << " " << -q.y() << "\n";
    }
    d << "\n\n";
  }
  // The camera as a small pyramid at the origin, looking along +z.
  const double s = 0.12 * depth, ax = s * w / (2.0 * std::max(w, h)), ay = s * h / (2.0 * std::max(w, h));
  std::ostringstream cam_lines;
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{-ax, -ay}, {ax, -ay}, {ax, ay}, {-ax, ay}, {-ax, -ay}})
    cam_lines << x << " " << s << " " << -y << "\n";
  cam_lines << "\n";
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{-ax, -ay}, {ax, -ay}, {ax, ay}, {-ax, ay}})
    cam_lines << "0 0 0\n" << x << " " << s << " " << -y << "\n\n";
  const std::string unit = cam.value("unit", std::string());
  std::ostringstream g;
  g << "set view 62, 32, 1, 1.3\nset xlabel " << GnuplotString("x (" + unit + ")") << "\nset ylabel "
    << GnuplotString("depth z (" + unit + ")") << "\nset zlabel " << GnuplotString("up (" + unit + ")")
    << "\nset ticslevel 0\nset key top left\n"
    << "splot 'boards.dat' using 1:2:3 with lines lw 1.5 lc rgb '#4c72b0' title 'boards', "
    << "'camera.dat' using 1:2:3 with lines lw 2 lc rgb '#c44e52' title 'camera'\n";
  AddFigure(doc, g.str(), {{"boards.dat", d.str()}, {"camera.dat", cam_lines.str()}},
            "The target's outline in every view, in the camera's frame, seen from beside and above the camera", o);
  std::ostringstream g2;
  g2 << "set size ratio -1\nset xlabel " << GnuplotString("depth z (" + unit + ")") << "\nset ylabel "
     << GnuplotString("up, -y (" + unit + ")") << "\nset grid\nset key top left\n"
     << "plot 'boards.dat' using 2:3 with lines lw 1.5 lc rgb '#4c72b0' title 'boards (side view)', "
     << "'camera.dat' using 2:3 with lines lw 2 lc rgb '#c44e52' title 'camera'\n";
  AddFigure(doc, g2.str(), {{"boards.dat", d.str()}, {"camera.dat", cam_lines.str()}},
            "The same from the side: the range of distances and tilts the views cover", o, 0, 420);
}

void ParameterSection(HtmlDocument* doc, const json& cam, const std::string& id, const std::string& hp) {
  doc->Section(id + "parameters", hp + "Parameters");
  const Camera camera = CameraFromJson(cam);
  const int n = 4 + NumDistortionCoefficients(camera.model());
  const json sd = cam.value("std_dev", json::object()), cov = cam.value("std_dev_covariance", json::object());
  std::vector<std::vector<std::string>> rows;
  for (int i = 0; i < n; ++i) {
    const std::string name = IntrinsicNames()[i];
    rows.push_back({name, Fmt("%.6f", camera.params()[i]), sd.contains(name) ? Cell(sd[name]) : "-",
                    cov.contains(name) ? Cell(cov[name]) : "-"});
  }
  doc->Table({"parameter", "value", "std dev (" + TextOr(cam, "std_dev_method", "not computed") + ")",
              "std dev (covariance, independent corner noise)"},
             rows);
  doc->Note("The first std dev is the one flexvi stands behind; the covariance's assumes independent corner noise "
            "and is on real images 2-5x too small (docs/uncertainty.md).");
}

void SummarySection(HtmlDocument* doc, const json& j) {
  doc->Section("summary", "Summary");
  const size_t used = j.at("views_used").size();
  doc->Paragraph("RMS reprojection error " + Fmt("%.4f", j.at("rms").get<double>()) + " px over " +
                 NumberCell(j, "points_used", "%.0f") + " corners in " + std::to_string(used) +
                 " views; " + std::to_string(j.value("rejected_corners", json::array()).size()) +
                 " corners rejected; image " + std::to_string(j.at("image_width").get<int>()) + " x " +
                 std::to_string(j.at("image_height").get<int>()) + " px; model " +
                 j.value("distortion_model", std::string("?")) + "; target " + j.value("pattern", std::string("?")) +
                 ".");
  if (j.contains("board_warp") && j.at("board_warp").contains("value"))
    doc->Paragraph("Board bow " + Fmt("%.4f", j["board_warp"]["value"][0].get<double>()) + ", " +
                   Fmt("%.4f", j["board_warp"]["value"][1].get<double>()) + " " + j.value("unit", std::string()) +
                   ".");
  if (!j.value("converged", true)) doc->Warning("The solver did not converge: " + j.value("solver_message", std::string()));
  bool mixed_listed = false;
  const std::string mixed = j.contains("mixed_cameras") ? j["mixed_cameras"].value("warning", std::string()) : "";
  for (const auto& w : j.value("warnings", json::array())) {
    doc->Warning(w.get<std::string>());
    mixed_listed = mixed_listed || w.get<std::string>() == mixed;
  }
  // Results before the top-level list held every warning (issue 23) had this one apart.
  if (!mixed_listed && j.contains("mixed_cameras") && j["mixed_cameras"].value("looks_mixed", false)) doc->Warning(mixed);
}

}  // namespace

void CameraSections(HtmlDocument* doc, const json& cam, const std::string& id, const std::string& hp,
                    const ReportOptions& o, double uncertainty_top) {
  ParameterSection(doc, cam, id, hp);
  ViewsSection(doc, cam, id, hp, o);
  WorstViewsSection(doc, cam, id, hp, o);
  ResidualSections(doc, cam, id, hp, o);
  ModelSections(doc, cam, id, hp, o, uncertainty_top);
  RejectedAndPoses(doc, cam, id, hp, o);
}

}  // namespace report_internal

using report_internal::json;

void ReportOptions::Check() const {
  plot.Check();
  Require(grid_columns >= 4 && grid_columns <= 200, "the report's grid must have 4..200 columns");
  Require(flag_view_factor > 0, "flag_view_factor must be positive");
}

json ProjectionUncertaintyJson(const ProjectionUncertainty& u) {
  if (!u.computed) return {{"computed", false}, {"reason", u.reason}};
  json maps = json::array();
  for (const auto& m : u.maps) {
    json grid = json::array();
    for (int r = 0; r < m.rows; ++r) {
      json row = json::array();
      for (int c = 0; c < m.cols; ++c) {
        const double v = m.std_dev_px[r * m.cols + c];
        row.push_back(std::isfinite(v) ? json(v) : json(nullptr));
      }
      grid.push_back(row);
    }
    maps.push_back({{"label", m.label}, {"at_infinity", m.at_infinity},
                    {"distance", m.at_infinity ? json(nullptr) : json(m.distance)}, {"cols", m.cols},
                    {"rows", m.rows}, {"std_dev_px", grid}});
  }
  return {{"computed", true}, {"method", u.method}, {"maps", maps}};
}

void AddCameraReportData(const MonoCalibrationResult& r, const std::vector<ViewObservations>& views,
                         const CornerResiduals& corners_error, const ProjectionUncertainty& uncertainty, json* j) {
  Require(r.views.size() == views.size() && corners_error.residuals.size() == views.size(),
          "internal: the views do not match the calibration's");
  (*j)["projection_uncertainty"] = ProjectionUncertaintyJson(uncertainty);
  (*j)["report_kind"] = "camera";
  const BoardExtent& extent = corners_error.extent;
  (*j)["target_extent"] = {extent.x_min, extent.x_max, extent.y_min, extent.y_max};
  std::vector<std::vector<char>> rejected(views.size());
  for (size_t v = 0; v < views.size(); ++v) rejected[v].assign(views[v].object_points.size(), 0);
  for (const auto& p : r.rejected_points) rejected.at(p.view).at(p.point) = 1;
  const auto& residuals = corners_error.residuals;
  json& used = (*j)["views_used"];
  for (size_t v = 0; v < views.size(); ++v) {
    Require(r.views[v].file == views[v].file && residuals[v].size() == views[v].image_points.size(),
            "internal: the views do not match the calibration's");
    json corners = json::array();
    for (size_t k = 0; k < views[v].object_points.size(); ++k) {
      const Eigen::Vector2d& e = residuals[v][k];
      if (!rejected[v][k])
        corners.push_back({views[v].image_points[k].x(), views[v].image_points[k].y(), e.x(), e.y()});
    }
    const Eigen::Vector3d rv = r.views[v].T_camera_target.AxisAngle(), t = r.views[v].T_camera_target.translation();
    if (v < used.size()) {
      used[v]["corners"] = corners;
      used[v]["T_camera_target"] = {{"rotation_vector", {rv.x(), rv.y(), rv.z()}}, {"translation", {t.x(), t.y(), t.z()}}};
    }
  }
  json& rc = (*j)["rejected_corners"];
  for (size_t k = 0; k < r.rejected_points.size() && k < rc.size(); ++k) {
    const auto& p = r.rejected_points[k];
    const Eigen::Vector2d px = views[p.view].image_points[p.point], e = residuals[p.view][p.point];
    rc[k]["pixel"] = {px.x(), px.y()};
    rc[k]["residual"] = {e.x(), e.y()};
  }
  if (r.intrinsics_covariance.rows() == kNumIntrinsics) {
    json m = json::array();
    for (int a = 0; a < kNumIntrinsics; ++a) {
      json row = json::array();
      for (int b = 0; b < kNumIntrinsics; ++b) row.push_back(r.intrinsics_covariance(a, b));
      m.push_back(row);
    }
    (*j)["intrinsics_covariance"] = m;
  }
}

std::string ReportHtml(const json& j, const ReportOptions& o) {
  o.Check();
  using namespace report_internal;
  ValidateResult(j);  // the drawing below reads what the schema checked, unchecked
  try {
    const std::string kind = j["report_kind"].get<std::string>();
    static const std::map<std::string, std::string> titles = {
        {"camera", "Camera calibration"},
        {"stereo", "Stereo rig calibration"},
        {"handeye", "Hand-eye calibration"},
        {"experiment-true-intrinsics", "Experiment: true intrinsics"},
        {"experiment-handeye-outliers", "Experiment: hand-eye outliers"},
        {"experiment-stereo-repeatability", "Experiment: stereo repeatability"},
        {"compare-camera", "Comparison of two camera calibrations"},
        {"compare-stereo", "Comparison of two stereo calibrations"}};
    const auto it = titles.find(kind);
    Require(it != titles.end(), "internal: report_kind " + Quote(kind, 40) + " has no title");
    HtmlDocument doc("flexvi: " + it->second);
    if (kind == "camera") {
      SummarySection(&doc, j);
      CameraSections(&doc, j, "", "", o);
    } else if (kind == "stereo") {
      StereoReport(&doc, j, o);
    } else if (kind == "handeye") {
      HandEyeReport(&doc, j, o);
    } else if (kind == "experiment-true-intrinsics") {
      TrueIntrinsicsReport(&doc, j, o);
    } else if (kind == "experiment-handeye-outliers") {
      HandEyeOutliersReport(&doc, j, o);
    } else if (kind == "experiment-stereo-repeatability") {
      StereoRepeatabilityReport(&doc, j, o);
    } else if (kind == "compare-camera") {
      CompareCameraReport(&doc, j, o);
    } else {
      CompareStereoReport(&doc, j, o);
    }
    return doc.Str();
  } catch (const json::exception& e) {
    throw Error("the result JSON lacks a field the report needs, or holds it with the wrong type (" +
                ShortReason(e.what()) + ")");
  }
}

}  // namespace flexvi
