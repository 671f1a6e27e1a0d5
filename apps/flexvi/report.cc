// flexvi report: the HTML report of a result JSON written earlier (--json, summary.json).
#include <memory>

#include "common.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/core/text.h"
#include "flexvi/report/report.h"

namespace flexvi::app {

namespace {

struct ReportArgs {
  std::string input, output;
};

void Run(const ReportArgs& a) {
  OutputSet outputs;
  outputs.AddFile(a.output);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadFile(a.input));
  } catch (const nlohmann::json::exception& e) {
    throw Error(Quote(a.input) + " is not JSON: " + ShortReason(e.what()));
  }
  std::string html;
  try {
    html = ReportHtml(j, ReportOptions());
  } catch (const Error& e) {
    throw Error(Quote(a.input) + ": " + e.what());  // which file the field is in
  }
  outputs.Write(a.output, html);
  outputs.Commit();
  std::printf("written %s\n", a.output.c_str());
}

}  // namespace

void AddReport(CLI::App* app) {
  auto args = std::make_shared<ReportArgs>();
  auto* cmd = app->add_subcommand("report", "HTML report of a result JSON (a command's --json, or summary.json)");
  cmd->add_option("result", args->input, "the result JSON")->required();
  cmd->add_option("-o,--output", args->output, "the HTML file to write")->required();
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
