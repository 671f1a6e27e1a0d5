// flexvi options --markdown (hidden): docs/options.md, printed from the operations' option
// tables (src/flexvi/ops/options_page.h).
#include <iostream>
#include <memory>

#include "common.h"
#include "flexvi/core/error.h"
#include "flexvi/ops/options_page.h"

namespace flexvi::app {

void AddOptions(CLI::App* app) {
  auto markdown = std::make_shared<bool>(false);
  auto* cmd = app->add_subcommand("options", "every operation's options (docs/options.md)");
  cmd->group("");  // hidden: a page for the docs, not a user's command
  cmd->add_flag("--markdown", *markdown, "print docs/options.md");
  cmd->callback([markdown]() {
    Require(*markdown, "give --markdown (the only output)");
    std::cout << ops::OptionsPage();
  });
}

}  // namespace flexvi::app
