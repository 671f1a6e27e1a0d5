// flexvi serve: the calibration service (docs/service.md). Parses its flags and prints the
// log; the service itself is src/flexvi/service.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <thread>

#include "common.h"
#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/output_set.h"
#include "flexvi/service/service.h"
#include "flexvi/target/detect.h"

namespace flexvi::app {

namespace {

std::atomic<int> g_stop_signal{0};

void OnStopSignal(int signal) { g_stop_signal = signal; }

struct ServeArgs {
  std::string config;
  ServeOptions options;
  std::string cache_dir;
  bool no_cache = false;
  int64_t max_request_bytes = ServeOptions().max_request_bytes;
  double shutdown_grace_s = 10;
};

// The options of `config` (NAME = VALUE lines, TOML or INI as CLI11 reads them; NAME a
// long option without its dashes) that the command line did not give.
void ApplyConfig(CLI::App* cmd, const std::string& path) {
  std::istringstream in(ReadFile(path, ReadLimit{1 << 20, "a --config file"}));
  std::vector<CLI::ConfigItem> items;
  try {
    items = CLI::ConfigTOML().from_config(in);
  } catch (const CLI::Error& e) {
    throw flexvi::Error("--config " + path + ": " + e.what());
  }
  for (const auto& item : items) {
    if (item.name == "++" || item.name == "--") continue;  // section markers
    Require(item.parents.empty() || (item.parents.size() == 1 && item.parents[0] == "serve"),
            "--config " + path + ": unknown section [" + CLI::detail::join(item.parents, ".") + "] (none, or [serve])");
    CLI::Option* option = nullptr;
    try {
      option = item.name == "config" ? nullptr : cmd->get_option("--" + item.name);
    } catch (const CLI::OptionNotFound&) {
    }
    Require(option != nullptr, "--config " + path + ": unknown option '" + item.name +
                                   "' (the long options of flexvi serve --help, without dashes)");
    if (option->count() > 0) continue;  // the command line's value wins
    try {
      option->add_result(item.inputs);
      option->run_callback();
    } catch (const CLI::Error& e) {
      throw flexvi::Error("--config " + path + ": " + item.name + ": " + e.what());
    }
  }
}

void Log(const std::string& line) {
  std::fprintf(stderr, "%s\n", line.c_str());
  std::fflush(stderr);
}

void Run(ServeArgs a) {
  // A long-running service reads for many jobs; its outputs are judged against the roots.
  RecordInputs(false);
  a.options.cache_dir = a.no_cache ? "" : (a.cache_dir.empty() ? DefaultCacheDir() : a.cache_dir);
  a.options.max_request_bytes = static_cast<size_t>(a.max_request_bytes);
  a.options.max_message_bytes =
      std::max<int64_t>(a.options.max_message_bytes, 4 * a.max_request_bytes);
  a.options.client_queue_bytes =
      std::max(a.options.client_queue_bytes, 4 * a.options.max_request_bytes);
  Service service(a.options);
  // SIGTERM (systemd's stop), SIGINT and SIGHUP: stop answering, let running jobs finish for
  // --shutdown-grace seconds, mark the rest interrupted, exit 0.
  // (main() blocks these signals in every thread and takes them on one: core/output_set.h.)
  SetInterruptHandler(OnStopSignal);
  char line[600];
  std::snprintf(line, sizeof(line),
                "flexvi: serving %s (registry %s, schema %d; %d unfinished jobs of an earlier run marked interrupted; %s)",
                a.options.bind.c_str(), a.options.db.c_str(), service.registry().SchemaVersion(),
                service.interrupted_at_start(),
                a.options.curve_secret_file.empty() ? "no encryption: loopback only" : "CURVE, authorized keys only");
  Log(line);
  std::atomic<bool> stop{false};
  std::thread watcher([&] {
    while (g_stop_signal.load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    stop = true;
  });
  try {
    service.Serve(stop, Log);
  } catch (...) {
    g_stop_signal = -1;
    watcher.join();
    throw;
  }
  watcher.join();
  const int signal = g_stop_signal.load();
  std::snprintf(line, sizeof(line), "flexvi: %s: stopping; running jobs may finish for %g s",
                signal == SIGTERM ? "SIGTERM" : signal == SIGINT ? "SIGINT" : signal == SIGHUP ? "SIGHUP" : "stop", a.shutdown_grace_s);
  Log(line);
  const ShutdownSummary s = service.Shutdown(a.shutdown_grace_s);
  std::snprintf(line, sizeof(line),
                "flexvi: stopped: %d running jobs ended in the grace period, %d interrupted, %d queued jobs marked "
                "interrupted",
                s.finished, s.interrupted_running, s.interrupted_queued);
  Log(line);
  if (s.left_behind) {
    std::snprintf(line, sizeof(line),
                  "flexvi: %d jobs did not stop within the grace period: exiting without them (the next start marks them "
                  "interrupted)",
                  s.abandoned);
    Log(line);
    std::_Exit(0);  // their threads still hold the Service: no destructor may run
  }
}

}  // namespace

void AddServe(CLI::App* app) {
  auto args = std::make_shared<ServeArgs>();
  auto* cmd = app->add_subcommand("serve", "the calibration service: JSON over ZeroMQ, a registry of versions");
  cmd->add_option("--config", args->config,
                  "read options from this file (NAME = VALUE lines, the long option names; packaging/flexvi-serve.conf); "
                  "the command line's override them");
  cmd->add_option("--bind", args->options.bind,
                  "ZeroMQ address: tcp on loopback, or ipc://PATH; any address with --curve-secret")
      ->capture_default_str();
  cmd->add_option("--db", args->options.db, "required: registry (SQLite file; created when absent)");
  cmd->add_option("--image-root", args->options.image_roots,
                  "folder whose files calibrations may read (repeatable); none: no files are read");
  cmd->add_option("--workers", args->options.workers, "calibrations run at once")
      ->check(CLI::Range(1, 64))->capture_default_str();
  cmd->add_option("--job-threads", args->options.job_threads, "threads one calibration uses (0: all cores)")
      ->check(CLI::Range(0, 256))->capture_default_str();
  cmd->add_option("--max-request-bytes", args->max_request_bytes, "larger requests get an error reply")
      ->check(CLI::Range(int64_t{1024}, int64_t{64} << 20))->capture_default_str();
  cmd->add_option("--curve-secret", args->options.curve_secret_file,
                  "the service's CURVE key pair (PREFIX.key_secret from flexvi keygen): encrypt, authenticate clients");
  cmd->add_option("--authorized-keys", args->options.authorized_keys,
                  "with --curve-secret: the clients' public keys (a file, one a line, or a folder of *.key files)");
  cmd->add_option("--client-queue", args->options.client_queue,
                  "requests of one client waiting to be answered; more get a busy reply")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--max-client-jobs", args->options.max_client_jobs,
                  "calibrations of one client queued or running; more get a busy reply")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--max-queued-jobs", args->options.max_queued_jobs,
                  "calibrations waiting for a worker, all clients; more get a busy reply")
      ->check(CLI::Range(1, 1000000))->capture_default_str();
  cmd->add_option("--shutdown-grace", args->shutdown_grace_s,
                  "on SIGTERM: seconds running jobs may take to finish before they are interrupted")
      ->check(CLI::Range(0.0, 86400.0))->capture_default_str();
  cmd->add_option("--cache", args->cache_dir, "detection cache folder (default ~/.cache/flexvi)");
  cmd->add_flag("--no-cache", args->no_cache, "detect every image again");
  cmd->callback([args, cmd]() {
    if (!args->config.empty()) ApplyConfig(cmd, args->config);
    Run(*args);
  });
}

}  // namespace flexvi::app
