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
// `jobs` lists this many jobs unless its request's `limit` says otherwise, and at most
// kMaxJobsListed (a reply stays well under a megabyte: a job's entry is about 160 bytes, a
// failed one's more with its one-line error).
inline constexpr int kDefaultJobsListed = 100;
inline constexpr int kMaxJobsListed = 1000;

struct ServeOptions {
  // Loopback (tcp://127.x.x.x, localhost, [::1]) or ipc:// without CURVE; any address with it.
  std::string bind = "tcp://127.0.0.1:5555";
  std::string db;                             // the registry file; required
  std::vector<std::string> image_roots;       // calibrate reads files only inside these
  std::string cache_dir;                      // detection cache; empty: none
  int workers = 2;                            // calibrations run at once (1..64)
  int job_threads = 1;                        // threads one calibration uses (detection, bootstrap); 0: all cores
  size_t max_request_bytes = 1 << 20;         // larger requests get an error reply
  // Requests larger than this are not even received: ZeroMQ drops the connection
  // (ZMQ_MAXMSGSIZE), so that no client can make the service allocate without bound.
  // Four times the request limit, so that a request somewhat too large still gets its
  // error reply: every connection may hold a few messages not yet taken in (ZMQ_RCVHWM,
  // service.cc), so this bounds memory per connection.
  int64_t max_message_bytes = 4 << 20;
  // CURVE (docs/service.md, Security): with the service's secret key every connection is
  // encrypted, and only clients whose public key `authorized_keys` lists are served (the
  // ZAP handler refuses the others' handshake: they get no reply). Required for a bind
  // that is not loopback; it may be used on loopback too.
  std::string curve_secret_file;  // PREFIX.key_secret from flexvi keygen; empty: no CURVE
  std::string authorized_keys;    // a file of public keys or a folder of *.key files; required with CURVE
  // Fairness. A client is a CURVE key when CURVE is on, else one connection.
  int client_queue = 64;          // requests of one client waiting to be answered; more get `busy`
  // Bytes of requests waiting to be answered: of one client, and of all; more get `busy`,
  // so that a flood of large requests from many connections holds a bounded amount of
  // memory.
  size_t client_queue_bytes = 4 << 20;
  size_t max_queued_bytes = 64 << 20;
  int max_client_jobs = 8;        // calibrations of one client queued or running; more get `busy`
  int max_queued_jobs = 1000;     // calibrations waiting for a worker, all clients; more get `busy`
  int busy_retry_ms = 200;        // the retry hint of a `busy` reply
  void Check() const;
};

// Throws flexvi::Error unless `endpoint` is tcp:// on a loopback address (127.0.0.0/8,
// localhost, [::1]) or ipc://: binding elsewhere lets other machines connect, which
// needs CURVE (ServeOptions::curve_secret_file).
void RequireLocalEndpoint(const std::string& endpoint);

// What Service::Shutdown did.
struct ShutdownSummary {
  int finished = 0;             // running jobs that finished within the grace period
  int interrupted_running = 0;  // running jobs stopped and marked interrupted
  int interrupted_queued = 0;   // queued jobs marked interrupted
  // Running jobs that had not stopped when the grace period ended (among interrupted_running):
  // left behind, `running` in the registry until the next start marks them interrupted.
  int abandoned = 0;
  // Workers or registry writes still running when the grace period ended: a process that
  // must stop now exits without destroying the Service (whose destructor waits for them).
  bool left_behind = false;
};

class Service {
 public:
  // Opens the registry and marks the jobs an earlier process left unfinished as
  // interrupted; starts the workers. Throws flexvi::Error.
  explicit Service(const ServeOptions& options);
  ~Service();  // stops running jobs (marked interrupted) and waits for the workers
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  int interrupted_at_start() const { return interrupted_at_start_; }
  Registry& registry() { return registry_; }

  // The reply (JSON text) to one request (JSON text). Never throws: every failure is an
  // {"ok": false, "error": ...} reply. `op` receives the operation's name for the log,
  // `ok` the reply's ok.
  // `client` names the sender for the per-client job limit. `busy` (optional) is set when
  // the reply is a `busy` refusal.
  std::string Handle(const std::string& request, std::string* op = nullptr, bool* ok = nullptr,
                     const std::string& client = "local", bool* busy = nullptr);

  // Binds and answers requests until `stop` becomes true (checked every 100 ms). Each
  // client's requests wait in its own queue (ServeOptions::client_queue; beyond it a
  // `busy` reply at once), and the queues are served in turn, one request each, so that a
  // flooding client delays the others by at most one request. `log` receives one line a
  // request (time, client, op, milliseconds, outcome: ok, error or busy) and one a refused
  // CURVE handshake; it is called from two threads, never at once. Throws flexvi::Error
  // when the address cannot be bound.
  void Serve(const std::atomic<bool>& stop, const std::function<void(const std::string&)>& log);

  // After Serve has returned (SIGTERM): no job is started any more; running jobs may finish
  // for `grace_s` seconds (less the last second, at most half of it), then are stopped at
  // their next solver iteration and marked interrupted, as are the queued ones. Returns
  // within `grace_s` of the call whatever the workers and the registry do: a job still
  // running then is counted in `abandoned`, and with `left_behind` the caller exits the
  // process at once (std::_Exit).
  // Finished results are all in the registry.
  ShutdownSummary Shutdown(double grace_s);

 private:
  struct LiveJob {
    std::string client;               // who submitted it (the per-client job limit)
    std::atomic<bool> cancel{false};
    std::atomic<bool> shutdown{false};  // stopped by Shutdown: interrupted, not cancelled
    std::mutex mutex;
    nlohmann::json progress;  // {"stage", "done", "total"}
    std::string unrecorded;   // an outcome the registry could not store (disk full)
  };
  nlohmann::json Dispatch(const nlohmann::json& request, std::string* op, const std::string& client);
  nlohmann::json OpCalibrate(const nlohmann::json& request, const std::string& client);
  nlohmann::json OpJob(const nlohmann::json& request);
  nlohmann::json OpJobs(const nlohmann::json& request);
  nlohmann::json OpDevices(const nlohmann::json& request);
  nlohmann::json OpVersion(const nlohmann::json& request);
  // Throws flexvi::Error naming the nearest known devices unless `device` has a version or a job.
  void RequireKnownDevice(const std::string& device);
  nlohmann::json OpCancel(const nlohmann::json& request);
  nlohmann::json OpCurrent(const nlohmann::json& request);
  nlohmann::json OpHistory(const nlohmann::json& request);
  nlohmann::json OpApprove(const nlohmann::json& request);
  nlohmann::json OpExport(const nlohmann::json& request);
  void WorkerLoop();
  void RunJob(int64_t id);
  std::shared_ptr<LiveJob> Live(int64_t id);
  void ForgetLiveLocked(int64_t id);  // queue_mutex_ held
  nlohmann::json BusyReply(const std::string& why) const;

  ServeOptions options_;
  ImageRoots roots_;
  Registry registry_;
  int interrupted_at_start_ = 0;
  std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<int64_t> queue_;
  std::map<int64_t, std::shared_ptr<LiveJob>> live_;
  std::map<std::string, int> client_jobs_;  // queued or running, per client
  // Finished jobs whose outcome the registry could not store (read-only, disk full): id ->
  // the reply's error, the oldest forgotten beyond kMaxUnrecorded.
  static constexpr size_t kMaxUnrecorded = 10000;
  std::map<int64_t, std::string> unrecorded_;
  std::condition_variable idle_cv_;         // a job finished
  int running_ = 0;
  bool stopping_ = false;
  bool queued_marked_ = true;     // Shutdown's marking of the queued jobs is done (queue_mutex_)
  std::thread shutdown_marker_;   // marks the queued jobs interrupted (Shutdown)
  std::map<std::string, std::string> authorized_keys_;  // public key (Z85) -> name
  std::string curve_public_, curve_secret_;
  std::vector<std::thread> workers_;
};

}  // namespace flexvi
