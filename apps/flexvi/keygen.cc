// flexvi keygen: a CURVE key pair for flexvi serve and its clients (docs/service.md, Security).
#include <cstdio>
#include <memory>

#include "common.h"
#include "flexvi/service/curve_keys.h"

namespace flexvi::app {

void AddKeygen(CLI::App* app) {
  auto prefix = std::make_shared<std::string>();
  auto* cmd = app->add_subcommand("keygen", "write a CURVE key pair: PREFIX.key (public) and PREFIX.key_secret (0600)");
  cmd->add_option("prefix", *prefix, "the files' name without extension, e.g. /etc/flexvi/server")->required();
  cmd->callback([prefix]() {
    WriteCurveKeyPair(*prefix, GenerateCurveKeyPair());
    std::printf("written %s.key (public: give it to the other side) and %s.key_secret (secret, mode 0600)\n",
                prefix->c_str(), prefix->c_str());
  });
}

}  // namespace flexvi::app
