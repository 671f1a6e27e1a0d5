// `flexvi serve`: the calibration service for a cell's software (docs/service.md). JSON
// requests over a ZeroMQ ROUTER socket, any number of clients at once; calibrations run on
// a pool of worker threads, so that a long one never delays a `ping`; every result is a
// version in the registry (registry.h). The library prints nothing: one log line a request
// goes to the caller's `log` function.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexvi/service/calibration_job.h"
#include "flexvi/service/registry.h"

namespace flexvi {

// The protocol version this build speaks (the requests' "version").
inline constexpr int kProtocolVersion = 1;

struct ServeOptions {
  std::string bind = "tcp://127.0.0.1:5555";  // loopback (or ipc://) only
  std::string db;                             // the registry file; required
  std::vector<std::string> image_roots;       // calibrate reads files only inside these
  std::string cache_dir;                      // detection cache; empty: none
  int workers = 2;                            // calibrations run at once (1..64)
  int job_threads = 1;                        // threads one calibration uses (detection, bootstrap); 0: all cores
  size_t max_request_bytes = 1 << 20;         // larger requests get an error reply
  // Requests larger than this are not even received: ZeroMQ drops the connection
  // (ZMQ_MAXMSGSIZE), so that no client can make the service allocate without bound.
  int64_t max_message_bytes = 64 << 20;
  void Check() const;
};

// Throws flexvi::Error unless `endpoint` is tcp:// on a loopback address (127.0.0.0/8,
// localhost, [::1]) or ipc://: binding elsewhere needs CURVE authentication, which is not
// implemented yet.
void RequireLocalEndpoint(const std::string& endpoint);

class Service {
 public:
  // Opens the registry and marks the jobs an earlier process left unfinished as
  // interrupted; starts the workers. Throws flexvi::Error.
  explicit Service(const ServeOptions& options);
  ~Service();  // cancels running jobs and waits for the workers
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  int interrupted_at_start() const { return interrupted_at_start_; }
  Registry& registry() { return registry_; }

  // The reply (JSON text) to one request (JSON text). Never throws: every failure is an
  // {"ok": false, "error": ...} reply. `op` receives the operation's name for the log,
  // `ok` the reply's ok.
  std::string Handle(const std::string& request, std::string* op = nullptr, bool* ok = nullptr);

  // Binds and answers requests until `stop` becomes true (checked every 100 ms). `log`
  // receives one line a request (time, client, op, milliseconds, outcome). Throws
  // flexvi::Error when the address cannot be bound.
  void Serve(const std::atomic<bool>& stop, const std::function<void(const std::string&)>& log);

 private:
  struct LiveJob {
    std::atomic<bool> cancel{false};
    std::mutex mutex;
    nlohmann::json progress;  // {"stage", "done", "total"}
    std::string unrecorded;   // an outcome the registry could not store (disk full)
  };
  nlohmann::json Dispatch(const nlohmann::json& request, std::string* op);
  nlohmann::json OpCalibrate(const nlohmann::json& request);
  nlohmann::json OpJob(const nlohmann::json& request);
  nlohmann::json OpCancel(const nlohmann::json& request);
  nlohmann::json OpCurrent(const nlohmann::json& request);
  nlohmann::json OpHistory(const nlohmann::json& request);
  nlohmann::json OpApprove(const nlohmann::json& request);
  nlohmann::json OpExport(const nlohmann::json& request);
  void WorkerLoop();
  void RunJob(int64_t id);
  std::shared_ptr<LiveJob> Live(int64_t id);

  ServeOptions options_;
  ImageRoots roots_;
  Registry registry_;
  int interrupted_at_start_ = 0;
  std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<int64_t> queue_;
  std::map<int64_t, std::shared_ptr<LiveJob>> live_;
  int running_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace flexvi
