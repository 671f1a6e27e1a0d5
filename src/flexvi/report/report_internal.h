// Pieces shared by the report pages (not a public interface).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexvi/camera/camera.h"
#include "flexvi/report/html.h"
#include "flexvi/report/report.h"

namespace flexvi::report_internal {

using nlohmann::json;

// A text as a double-quoted gnuplot data-file string (quotes and control characters
// replaced): data files are read, never run.
std::string DataLabel(const std::string& text);
std::string BaseName(const std::string& path);
// The folder all `paths` share ("" when they are in different folders or none); tables then
// show base names and name the folder once.
std::string CommonFolder(const std::vector<std::string>& paths);
// `path` without `folder` + "/" when it starts with it.
std::string Shorten(const std::string& path, const std::string& folder);
// gnuplot commands: image axes (x right, y down, square pixels) over width x height.
std::string ImageAxes(int width, int height);
// The camera of a result JSON object holding camera_matrix (or `matrix_key`),
// distortion_coefficients (or `distortion_key`), image_width and image_height.
Camera CameraFromJson(const json& j, const std::string& matrix_key = "camera_matrix",
                      const std::string& distortion_key = "distortion_coefficients");
// A value or a status text ("fixed") as a cell.
std::string Cell(const json& v, const char* format = "%.6g");
// The number `o[key]` formatted, or why there is none: the status text it holds
// ("fixed"), "not computed" for null, "not in the result" when absent. Never a 0 that
// was not computed.
std::string NumberCell(const json& o, const std::string& key, const char* format = "%.6g");
// The text `o[key]`, or `fallback` when it is absent or null.
std::string TextOr(const json& o, const std::string& key, const std::string& fallback);
// `value` formatted when it is finite, else `none`: a derived number (a ratio) that is
// not defined is never printed as inf or nan.
std::string FiniteOr(const char* format, double value, const std::string& none = "-");
// The number `o[key]` for a gnuplot data file, or NaN (gnuplot leaves the point out).
std::string DataNumber(const json& o, const std::string& key);
void AddFigure(HtmlDocument* doc, const std::string& commands, const std::map<std::string, std::string>& data,
               const std::string& caption, const ReportOptions& o, int width = 0, int height = 0);
Eigen::MatrixXd MatrixFromJson(const json& j);
// Bytes (an encoded JPEG) as base64, for a data: URI.
std::string Base64(const std::vector<unsigned char>& bytes);

// The camera sections (views, residuals, coverage, distortion, uncertainty, rejected
// corners, poses, parameters) of a camera object, ids prefixed by `id_prefix`, headings
// by `heading_prefix`; the uncertainty maps coloured from 0 to `uncertainty_top` px (the
// page's largest cell, UncertaintyTop over its cameras; 0: this camera's).
void CameraSections(HtmlDocument* doc, const json& camera, const std::string& id_prefix,
                    const std::string& heading_prefix, const ReportOptions& o, double uncertainty_top = 0);
// The largest cell of a camera object's uncertainty maps (0 when none).
double UncertaintyTop(const json& camera);

void StereoReport(HtmlDocument* doc, const json& j, const ReportOptions& o);
void HandEyeReport(HtmlDocument* doc, const json& j, const ReportOptions& o);
void TrueIntrinsicsReport(HtmlDocument* doc, const json& j, const ReportOptions& o);
void HandEyeOutliersReport(HtmlDocument* doc, const json& j, const ReportOptions& o);
void StereoRepeatabilityReport(HtmlDocument* doc, const json& j, const ReportOptions& o);
void CompareCameraReport(HtmlDocument* doc, const json& j, const ReportOptions& o);
void CompareStereoReport(HtmlDocument* doc, const json& j, const ReportOptions& o);

}  // namespace flexvi::report_internal
