// flexvi client: one request to flexvi serve (docs/service.md) from a shell or script.
#include <cstdio>
#include <memory>

#include "common.h"
#include "flexvi/core/error.h"
#include "flexvi/core/output_set.h"
#include "flexvi/service/client.h"

namespace flexvi::app {

namespace {

struct ClientArgs {
  std::string op;
  std::string server = "tcp://127.0.0.1:5555";
  double timeout_s = 30;
  double wait_s = 0;
  std::string output;
  std::string server_key;
  std::string curve_secret;
  std::vector<std::string> fields;
};

void Run(const ClientArgs& a) {
  Require(a.server_key.empty() == a.curve_secret.empty(),
          "--server-key and --curve-secret go together: the service's public key and this client's key pair");
  std::unique_ptr<ClientCurveKeys> keys;
  if (!a.server_key.empty()) {
    keys = std::make_unique<ClientCurveKeys>();
    keys->server_public_key = ReadCurvePublicFile(a.server_key);
    keys->client = ReadCurveSecretFile(a.curve_secret);
  }
  OutputSet outputs;
  if (!a.output.empty()) outputs.AddFile(a.output);
  nlohmann::json request = {{"op", a.op}};
  for (const auto& f : a.fields) {
    const size_t eq = f.find('=');
    Require(eq != std::string::npos && eq > 0, "field '" + f + "' must be NAME=TEXT or NAME:=JSON");
    if (f[eq - 1] == ':') {
      const auto value = nlohmann::json::parse(f.substr(eq + 1), nullptr, false);
      Require(!value.is_discarded(), "field " + f.substr(0, eq - 1) + ":= is not JSON");
      request[f.substr(0, eq - 1)] = value;
    } else {
      request[f.substr(0, eq)] = f.substr(eq + 1);
    }
  }
  nlohmann::json reply = ServiceRequest(a.server, request, a.timeout_s, keys.get());
  Require(reply["ok"].get<bool>(), reply.value("error", std::string("the service refused the request")));
  if (a.wait_s > 0 && (a.op == "calibrate" || a.op == "capture")) {
    Info("job " + std::to_string(reply["job"].get<int64_t>()) + " queued; waiting");
    reply = WaitForJob(a.server, reply["job"].get<int64_t>(), a.wait_s, keys.get());
    Require(reply["ok"].get<bool>(), reply.value("error", std::string("the service refused the request")));
    const std::string state = reply["state"].get<std::string>();
    Require(state == "done", "job " + std::to_string(reply["job"].get<int64_t>()) + " " + state +
                                 (reply.contains("error") ? ": " + reply["error"].get<std::string>() : ""));
  }
  if (!a.output.empty()) {
    Require(reply.contains("text") && reply["text"].is_string(), "the reply has no text to write (-o is for export)");
    outputs.Write(a.output, reply["text"].get<std::string>());
    outputs.Commit();
    std::printf("written %s\n", a.output.c_str());
    return;
  }
  reply.erase("id");
  std::printf("%s\n", reply.dump(1).c_str());
}

}  // namespace

void AddClient(CLI::App* app) {
  auto args = std::make_shared<ClientArgs>();
  auto* cmd = app->add_subcommand("client", "send one request to flexvi serve (docs/service.md)");
  cmd->add_option("op", args->op,
                  "ping, calibrate, capture, job, jobs, cancel, devices, current, history, version, approve or export")
      ->required();
  cmd->add_option("fields", args->fields, "request fields: NAME=TEXT or NAME:=JSON (job:=3, options:='{\"seed\":2}')");
  cmd->add_option("--server", args->server, "the service's address")->capture_default_str();
  cmd->add_option("--timeout", args->timeout_s, "seconds to wait for a reply")->check(CLI::Range(0.1, 86400.0))->capture_default_str();
  cmd->add_option("--wait", args->wait_s, "calibrate, capture: wait up to this many seconds for the job to finish")
      ->check(CLI::Range(0.0, 86400.0));
  cmd->add_option("-o,--output", args->output, "export: write the reply's text to this file");
  cmd->add_option("--server-key", args->server_key, "CURVE: the service's public key file (its PREFIX.key)");
  cmd->add_option("--curve-secret", args->curve_secret,
                  "CURVE: this client's key pair (PREFIX.key_secret; its public key in the service's --authorized-keys)");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
