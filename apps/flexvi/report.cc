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
  const std::string text = ReadFile(a.input, kResultFile);
  // Parsed without exceptions: nlohmann's parse text ("last read: ...") says nothing to a user.
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  const size_t first = text.find_first_not_of(" \t\r\n");
  const bool yaml = first != std::string::npos && (text.compare(first, 5, "%YAML") == 0 || text.compare(first, 3, "---") == 0);
  Require(!j.is_discarded() && j.is_object(),
          Quote(a.input) + (yaml ? " is a YAML file" : j.is_discarded() ? " is not JSON" : " is not a JSON object") +
              ": flexvi report reads a result JSON, the --json output of a calibrate command (flexvi calibrate "
              "camera ... --json > result.json) or an experiment's summary.json");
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
