// flexvi serve: the calibration service (docs/service.md). Parses its flags and prints the
// log; the service itself is src/flexvi/service.
#include <atomic>
#include <cstdio>
#include <memory>

#include "common.h"
#include "flexvi/service/service.h"
#include "flexvi/target/detect.h"

namespace flexvi::app {

namespace {

struct ServeArgs {
  ServeOptions options;
  std::string cache_dir;
  bool no_cache = false;
  int64_t max_request_bytes = ServeOptions().max_request_bytes;
};

void Run(ServeArgs a) {
  a.options.cache_dir = a.no_cache ? "" : (a.cache_dir.empty() ? DefaultCacheDir() : a.cache_dir);
  a.options.max_request_bytes = static_cast<size_t>(a.max_request_bytes);
  Service service(a.options);
  std::fprintf(stderr, "flexvi: serving %s (registry %s, schema %d; %d unfinished jobs of an earlier run marked interrupted)\n",
               a.options.bind.c_str(), a.options.db.c_str(), service.registry().SchemaVersion(),
               service.interrupted_at_start());
  std::fflush(stderr);
  // Runs until a signal ends the process (SIGINT, SIGTERM: exit 128 + signal; the registry
  // stays consistent, and running jobs are reported interrupted at the next start).
  std::atomic<bool> stop{false};
  service.Serve(stop, [](const std::string& line) {
    std::fprintf(stderr, "%s\n", line.c_str());
    std::fflush(stderr);
  });
}

}  // namespace

void AddServe(CLI::App* app) {
  auto args = std::make_shared<ServeArgs>();
  auto* cmd = app->add_subcommand("serve", "the calibration service: JSON over ZeroMQ, a registry of versions");
  cmd->add_option("--bind", args->options.bind, "ZeroMQ address: tcp on loopback, or ipc://PATH")->capture_default_str();
  cmd->add_option("--db", args->options.db, "registry (SQLite file; created when absent)")->required();
  cmd->add_option("--image-root", args->options.image_roots,
                  "folder whose files calibrations may read (repeatable); none: no files are read");
  cmd->add_option("--workers", args->options.workers, "calibrations run at once")
      ->check(CLI::Range(1, 64))->capture_default_str();
  cmd->add_option("--job-threads", args->options.job_threads, "threads one calibration uses (0: all cores)")
      ->check(CLI::Range(0, 256))->capture_default_str();
  cmd->add_option("--max-request-bytes", args->max_request_bytes, "larger requests get an error reply")
      ->check(CLI::Range(int64_t{1024}, int64_t{64} << 20))->capture_default_str();
  cmd->add_option("--cache", args->cache_dir, "detection cache folder (default ~/.cache/flexvi)");
  cmd->add_flag("--no-cache", args->no_cache, "detect every image again");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
