// docs/options.md: every operation's options, printed from the Request tables (option_spec.h)
// so that the page cannot drift from what the command line, Python and the service read.
// `flexvi options --markdown` prints it; a test compares it with the committed page.
#pragma once

#include <string>

namespace flexvi::ops {

std::string OptionsPage();

}  // namespace flexvi::ops
