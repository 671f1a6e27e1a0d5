#include "flexvi/service/service.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <new>
#include <regex>
#include <thread>

#include <opencv2/core.hpp>
#include <zmq.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"
#include "flexvi/service/capture_job.h"
#include "flexvi/service/curve_keys.h"

using nlohmann::json;

namespace flexvi {

namespace {

// Messages libzmq holds per connection before it stops reading it (ZMQ_RCVHWM).
constexpr int kReceiveHighWaterMark = 4;
// Bytes of credit a waiting client gets a turn (deficit round robin in Service::Serve).
constexpr size_t kServeQuantum = 64 << 10;
// Bytes of requests taken in between two turns of answering.
constexpr size_t kIntakeBytes = 8 << 20;
// A refused request larger than this is answered without its id (not parsed).
constexpr size_t kIdParseBytes = 64 << 10;

const ServeOptions& Checked(const ServeOptions& o) {
  o.Check();
  return o;
}

// A non-negative integer field that fits int64 (2^63 would wrap negative).
int64_t IdOf(const json& v, const std::string& message) {
  Require(v.is_number_unsigned() || (v.is_number_integer() && v.get<int64_t>() >= 0), message);
  Require(!v.is_number_unsigned() || v.get<uint64_t>() <= static_cast<uint64_t>(INT64_MAX), message);
  return v.get<int64_t>();
}

// A request's "id", which the reply repeats: a string of at most 100 characters or a
// non-negative integer that fits int64 (a float such as 1.5 or 1e30, a negative or a
// larger integer is refused rather than dropped from the reply unsaid).
bool RepeatableId(const json& id) {
  return (id.is_string() && id.get<std::string>().size() <= 100) ||
         (id.is_number_unsigned() &&
          id.get<uint64_t>() <= static_cast<uint64_t>(INT64_MAX)) ||
         (id.is_number_integer() && !id.is_number_unsigned() && id.get<int64_t>() >= 0);
}

int64_t JobIdField(const json& request) {
  Require(request.contains("job"), "'job' is missing (the id calibrate returned)");
  return IdOf(request["job"], "'job' must be an integer (the id calibrate returned)");
}

std::string DeviceField(const json& request) {
  Require(request.contains("device"), "'device' is missing");
  Require(request["device"].is_string(), "'device' must be a string");
  const std::string d = request["device"].get<std::string>();
  Require(!d.empty() && d.size() <= 200, "'device' must have 1 to 200 characters");
  return d;
}

json ParseStored(const std::string& text) {
  json j = json::parse(text, nullptr, false);
  return j.is_discarded() ? json(text) : j;
}

// A version whole (current, version, job, export json). Its number is `calibration`, the
// name requests use for it; `version` repeats it for the clients written before (the word
// also names the protocol's version in every request: docs/service.md, Messages).
// What a version is, when and from what tool: the fields a whole version and its summary share.
json VersionHeaderJson(const CalibrationRecord& c, bool is_current) {
  return {{"calibration", c.id},   {"version", c.id},
          {"device", c.device},    {"kind", c.kind},
          {"job", c.job_id},       {"created_utc", c.created_utc},
          {"tool_version", c.tool_version}, {"current", is_current},
          {"options", ParseStored(c.options_json)}};
}

json VersionJson(const CalibrationRecord& c, bool is_current) {
  json out = VersionHeaderJson(c, is_current);
  out["inputs"] = ParseStored(c.inputs_json);
  out["uncertainty"] = ParseStored(c.uncertainty_json);
  out["result"] = ParseStored(c.result_json);
  return out;
}

// The result's fields a history entry keeps: the figures one reads to tell versions apart.
// Lists of views, pairs or movements become their lengths (`counts`).
json ResultSummary(const json& result) {
  json out = json::object();
  if (!result.is_object()) return out;
  for (const char* key : {"rms", "reprojection_rms_px", "image_width", "image_height", "camera_matrix",
                          "distortion_model", "distortion_coefficients", "M1", "D1", "M2", "D2", "R", "T",
                          "focal_scale", "translation", "quaternion_xyzw", "method", "setup",
                          "translation_variance_sum", "converged", "warnings"})
    if (result.contains(key)) out[key] = result[key];
  json counts = json::object();
  for (const char* key : {"views_used", "views_rejected", "pairs", "pairs_used", "movements", "images_left_out"})
    if (result.contains(key) && result[key].is_array()) counts[key] = result[key].size();
  if (!counts.empty()) out["counts"] = counts;
  return out;
}

// A version in brief, for `history`: what it is, when and from what, its options and its
// main figures; `version` (the op) or `current` gives it whole.
json VersionSummaryJson(const CalibrationRecord& c, bool is_current) {
  const json inputs = ParseStored(c.inputs_json);
  int64_t input_bytes = 0;
  if (inputs.is_array())
    for (const json& i : inputs)
      if (i.is_object() && i.contains("bytes") && i["bytes"].is_number_integer()) input_bytes += i["bytes"].get<int64_t>();
  json out = VersionHeaderJson(c, is_current);
  out["inputs"] = {{"count", inputs.is_array() ? inputs.size() : 0}, {"bytes", input_bytes}};
  out["result"] = ResultSummary(ParseStored(c.result_json));
  return out;
}

// How a calibrate or capture request's options were read (calibration_job.h).
std::vector<std::string> RequestNotes(const json& request) {
  if (request.value("op", "") == "capture") return CalibrateRequestNotes(CalibrateRequestOfCapture(request));
  return CalibrateRequestNotes(request);
}

std::string QuotedList(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + Quote(n, 200);
  return out;
}

// The CLI's texts for what is not a flexvi::Error (apps/flexvi/main.cc).
std::string FailureText(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const Error& e) {
    return e.what();
  } catch (const cv::Exception& e) {
    return "OpenCV could not process the input (" + ShortReason(e.err) + ")";
  } catch (const std::bad_alloc&) {
    return "out of memory: the input is too large for this machine (fewer or smaller images or poses)";
  } catch (const std::exception& e) {
    return std::string("internal error: ") + ShortReason(e.what(), 200) + " (please report it)";
  } catch (...) {
    return "internal error: an unknown exception (please report it)";
  }
}

}  // namespace

void ServeOptions::Check() const {
  Require(!db.empty(), "--db is required: the registry file (created when absent)");
  Require(workers >= 1 && workers <= 64, "--workers must be in [1, 64]");
  Require(job_threads >= 0 && job_threads <= 256, "--job-threads must be in [0, 256]");
  Require(max_request_bytes >= 1024 && static_cast<int64_t>(max_request_bytes) <= max_message_bytes,
          "the request size limit must be at least 1024 bytes and at most the message limit");
  Require(client_queue >= 1 && client_queue <= 100000, "--client-queue must be in [1, 100000]");
  Require(
      client_queue_bytes >= max_request_bytes && max_queued_bytes >= client_queue_bytes,
      "the queued-bytes limits must hold at least one request of the largest size");
  Require(max_client_jobs >= 1 && max_client_jobs <= 100000, "--max-client-jobs must be in [1, 100000]");
  Require(max_queued_jobs >= 1 && max_queued_jobs <= 1000000, "--max-queued-jobs must be in [1, 1000000]");
  Require(busy_retry_ms >= 1 && busy_retry_ms <= 3600000, "the busy retry hint must be in [1, 3600000] ms");
  if (curve_secret_file.empty()) {
    Require(authorized_keys.empty(), "--authorized-keys needs --curve-secret (the service's key pair, flexvi keygen)");
    RequireLocalEndpoint(bind);
    return;
  }
  Require(!authorized_keys.empty(), "--curve-secret needs --authorized-keys: the public keys of the clients to "
                                    "serve (a file, one a line, or a folder of *.key files)");
  Require(CurveAvailable(), "this libzmq was built without CURVE (zmq_has(\"curve\") is false): the service cannot "
                            "encrypt; bind to loopback without --curve-secret");
}

void RequireLocalEndpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 && endpoint.size() > 6) return;
  static const std::regex tcp(R"(tcp://(\[::1\]|localhost|127\.\d{1,3}\.\d{1,3}\.\d{1,3}):(\d{1,5}))");
  std::smatch m;
  if (std::regex_match(endpoint, m, tcp)) {
    const int port = std::stoi(m[2].str());
    Require(port >= 1 && port <= 65535, "--bind " + endpoint + ": the port must be in 1..65535");
    return;
  }
  throw Error("--bind " + endpoint.substr(0, 100) +
              " is not a loopback address (tcp://127.0.0.1:PORT, tcp://localhost:PORT, tcp://[::1]:PORT or "
              "ipc://PATH): other machines could reach the service, which needs CURVE encryption and client "
              "keys: --curve-secret FILE --authorized-keys DIR_OR_FILE (flexvi keygen)");
}

Service::Service(const ServeOptions& options)
    : options_(Checked(options)), roots_(ImageRoots::FromFolders(options.image_roots)), registry_(options.db) {
  if (!options_.curve_secret_file.empty()) {
    const CurveKeyPair keys = ReadCurveSecretFile(options_.curve_secret_file);
    curve_public_ = keys.public_key;
    curve_secret_ = keys.secret_key;
    authorized_keys_ = ReadAuthorizedKeys(options_.authorized_keys);
  }
  interrupted_at_start_ = registry_.MarkUnfinishedInterrupted();
  for (int i = 0; i < options_.workers; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

Service::~Service() {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stopping_ = true;
    for (auto& [id, live] : live_) {
      live->shutdown = true;  // interrupted, not cancelled: nobody asked for it
      live->cancel = true;
    }
  }
  queue_cv_.notify_all();
  // Joined even after Shutdown left them behind (the threads use this object); a process
  // that must not wait exits without destroying the Service (flexvi serve: std::_Exit).
  for (auto& t : workers_) t.join();
  if (shutdown_marker_.joinable()) shutdown_marker_.join();
}

void Service::ForgetLiveLocked(int64_t id) {
  const auto it = live_.find(id);
  if (it == live_.end()) return;
  const auto c = client_jobs_.find(it->second->client);
  if (c != client_jobs_.end() && --c->second <= 0) client_jobs_.erase(c);
  {
    // An outcome the registry could not store stays known while this process lives (the
    // registry still says running; a restart reports the job interrupted).
    std::lock_guard<std::mutex> lock(it->second->mutex);
    if (!it->second->unrecorded.empty()) {
      if (unrecorded_.size() >= kMaxUnrecorded) unrecorded_.erase(unrecorded_.begin());
      unrecorded_[id] = it->second->unrecorded;
    }
  }
  live_.erase(it);
}

json Service::BusyReply(const std::string& why) const {
  return {{"ok", false}, {"busy", true}, {"retry_after_ms", options_.busy_retry_ms},
          {"error", "busy: " + why + "; retry after " + std::to_string(options_.busy_retry_ms) + " ms"}};
}

std::shared_ptr<Service::LiveJob> Service::Live(int64_t id) {
  std::lock_guard<std::mutex> lock(queue_mutex_);
  const auto it = live_.find(id);
  return it == live_.end() ? nullptr : it->second;
}

void Service::WorkerLoop() {
  for (;;) {
    int64_t id = 0;
    {
      std::unique_lock<std::mutex> lock(queue_mutex_);
      queue_cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;  // queued jobs stay queued: the next start reports them interrupted
      id = queue_.front();
      queue_.pop_front();
      ++running_;
    }
    RunJob(id);
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      --running_;
      ForgetLiveLocked(id);
    }
    idle_cv_.notify_all();
  }
}

void Service::RunJob(int64_t id) {
  const std::shared_ptr<LiveJob> live = Live(id);
  if (!live) return;
  try {
    const auto job = registry_.Job(id);
    Require(job.has_value(), "job " + std::to_string(id) + " vanished from the registry");
    if (job->state != kJobQueued) return;  // cancelled while queued
    if (live->cancel) {  // cancelled as it left the queue
      registry_.SetJobState(id, kJobCancelled);
      return;
    }
    registry_.SetJobState(id, kJobRunning);
    JobContext context;
    context.cache_dir = options_.cache_dir;
    context.cancel = &live->cancel;
    context.threads = options_.job_threads;
    context.progress = [live](const std::string& stage, size_t done, size_t total) {
      std::lock_guard<std::mutex> lock(live->mutex);
      live->progress = {{"stage", stage}, {"done", done}, {"total", total}};
    };
    const json request = json::parse(job->request_json);
    // Whatever the job opens is checked against the image roots (core/files.h), and its
    // file work (a glob's walk, the duplicate check's hashing) stops at a cancel.
    const ScopedReadRoots read_roots(&roots_.roots, &roots_.named, &live->cancel);
    CalibrationRecord record = request.value("op", "") == "capture" ? RunCaptureJob(request, roots_, context)
                                                                    : RunCalibrationJob(request, roots_, context);
    record.job_id = id;
    registry_.AddCalibration(record, request.value("approve", false));
    return;
  } catch (...) {
    const std::string text = FailureText(std::current_exception());
    const bool interrupted = live->shutdown.load();
    const bool cancelled = live->cancel.load() && !interrupted;
    const char* state = interrupted ? kJobInterrupted : cancelled ? kJobCancelled : kJobFailed;
    try {
      registry_.SetJobState(id, state, interrupted || cancelled ? "" : text);
    } catch (...) {
      // The registry cannot be written (disk full, read-only): the client still learns
      // what happened while this process lives.
      std::lock_guard<std::mutex> lock(live->mutex);
      live->unrecorded = (interrupted || cancelled ? std::string(state) : text) + "; the registry could not record it: " +
                         FailureText(std::current_exception());
    }
  }
}

std::string Service::Handle(const std::string& text, std::string* op, bool* ok, const std::string& client,
                            bool* busy) {
  if (op) *op = "?";
  if (ok) *ok = false;
  if (busy) *busy = false;
  json request;
  json reply;
  try {
    Require(text.size() <= options_.max_request_bytes,
            "the request has " + std::to_string(text.size()) + " bytes, over the limit of " +
                std::to_string(options_.max_request_bytes));
    request = json::parse(text, nullptr, false);
    Require(!request.is_discarded(), "the request is not JSON");
    Require(request.is_object(), "the request must be a JSON object");
    Require(!request.contains("id") || RepeatableId(request["id"]),
            "'id' must be a string of at most 100 characters or a whole number from 0 to "
            "2^63-1 "
            "(the reply repeats it)");
    reply = Dispatch(request, op, client);
    if (reply.contains("busy")) {
      if (busy) *busy = true;
    } else {
      reply["ok"] = true;
      if (ok) *ok = true;
    }
  } catch (...) {
    reply = {{"ok", false}, {"error", FailureText(std::current_exception())}};
  }
  if (request.is_object() && request.contains("id") && RepeatableId(request["id"]))
    reply["id"] = request["id"];
  return reply.dump(-1, ' ', false, json::error_handler_t::replace);
}

json Service::Dispatch(const json& request, std::string* op_out, const std::string& client) {
  Require(request.contains("version"), "'version' is missing (this service speaks protocol version " +
                                           std::to_string(kProtocolVersion) + ")");
  Require(request["version"].is_number_integer() && request["version"].get<int64_t>() == kProtocolVersion,
          "protocol version " + request["version"].dump().substr(0, 20) + " is not served (this service speaks " +
              std::to_string(kProtocolVersion) + ")");
  Require(request.contains("op"), "'op' is missing");
  Require(request["op"].is_string(), "'op' must be a string");
  const std::string op = request["op"].get<std::string>();
  if (op_out) *op_out = op.substr(0, 20);
  if (op == "ping") {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    return {{"version", kProtocolVersion}, {"tool_version", ToolVersion()},
            {"jobs_running", running_}, {"jobs_queued", queue_.size()}};
  }
  if (op == "calibrate" || op == "capture") return OpCalibrate(request, client);
  if (op == "job") return OpJob(request);
  if (op == "jobs") return OpJobs(request);
  if (op == "devices") return OpDevices(request);
  if (op == "version") return OpVersion(request);
  if (op == "cancel") return OpCancel(request);
  if (op == "current") return OpCurrent(request);
  if (op == "history") return OpHistory(request);
  if (op == "approve") return OpApprove(request);
  if (op == "export") return OpExport(request);
  throw Error("unknown op " + Quote(op, 40) +
              ": ping, calibrate, capture, job, jobs, cancel, devices, current, history, version, approve or export");
}

json Service::OpCalibrate(const json& request, const std::string& client) {
  // `capture` (capture_job.h): views from a camera, then a camera calibration, one job.
  const bool capture = request["op"] == "capture";
  if (capture) CheckCaptureRequest(request, roots_);
  else CheckCalibrateRequest(request, roots_);
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    Require(!stopping_, "the service is shutting down: submit the calibration again when it is back");
    const auto c = client_jobs_.find(client);
    if (c != client_jobs_.end() && c->second >= options_.max_client_jobs)
      return BusyReply("this client has " + std::to_string(c->second) +
                       " calibrations queued or running, the limit (--max-client-jobs)");
    if (queue_.size() >= static_cast<size_t>(options_.max_queued_jobs))
      return BusyReply(std::to_string(queue_.size()) + " calibrations are waiting for a worker, the limit "
                       "(--max-queued-jobs)");
  }
  const int64_t id = registry_.AddJob(capture ? (request.contains("stereo") ? "stereo" : "camera")
                                              : request["kind"].get<std::string>(),
                                      request["device"].get<std::string>(), request.dump());
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    auto live = std::make_shared<LiveJob>();
    live->client = client;
    live_[id] = live;
    ++client_jobs_[client];
    queue_.push_back(id);
  }
  queue_cv_.notify_one();
  json reply = {{"job", id}, {"state", kJobQueued}};
  const std::vector<std::string> notes = RequestNotes(request);
  if (!notes.empty()) reply["notes"] = notes;
  return reply;
}

json Service::OpJob(const json& request) {
  const int64_t id = JobIdField(request);
  const auto job = registry_.Job(id);
  Require(job.has_value(), "no job " + std::to_string(id));
  json reply = {{"job", id}, {"kind", job->kind}, {"device", job->device}, {"state", job->state},
                {"created_utc", job->created_utc}, {"updated_utc", job->updated_utc}};
  if (!job->error.empty()) reply["error"] = job->error;
  // What the request's options were applied as (another kind's option name, say): the
  // calibrate reply's notes, again from the request as recorded.
  const json recorded = json::parse(job->request_json, nullptr, false);
  if (recorded.is_object()) {
    try {
      const std::vector<std::string> notes = RequestNotes(recorded);
      if (!notes.empty()) reply["notes"] = notes;
    } catch (const std::exception&) {
      // A request of an older build that this one reads otherwise: no notes.
    }
  }
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    const auto u = unrecorded_.find(id);
    if (u != unrecorded_.end()) {
      reply["state"] = kJobFailed;
      reply["error"] = u->second;
    }
  }
  if (const auto live = Live(id)) {
    std::lock_guard<std::mutex> lock(live->mutex);
    if (!live->progress.is_null()) reply["progress"] = live->progress;
    if (live->cancel) reply["cancel_requested"] = true;
    if (!live->unrecorded.empty()) {
      reply["state"] = kJobFailed;
      reply["error"] = live->unrecorded;
    }
  }
  if (job->state == kJobDone && job->calibration_id != 0) {
    const auto c = registry_.Calibration(job->calibration_id);
    if (c) {
      const auto current = registry_.Current(c->device);
      reply["calibration"] = VersionJson(*c, current && current->id == c->id);
    }
  }
  return reply;
}

json Service::OpCancel(const json& request) {
  const int64_t id = JobIdField(request);
  const auto job = registry_.Job(id);
  Require(job.has_value(), "no job " + std::to_string(id));
  const auto live = Live(id);
  Require(live && (job->state == kJobQueued || job->state == kJobRunning),
          "job " + std::to_string(id) + " is " + job->state + ": only queued or running jobs can be cancelled");
  live->cancel = true;
  if (job->state == kJobQueued) {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    const auto it = std::find(queue_.begin(), queue_.end(), id);
    if (it != queue_.end()) {
      queue_.erase(it);
      ForgetLiveLocked(id);
      registry_.SetJobState(id, kJobCancelled);
      return {{"job", id}, {"state", kJobCancelled}};
    }
  }
  // Running: it stops at its next progress point (between images, at the solver's next
  // iteration, between bootstrap resamples); the state says cancelled once it has.
  return {{"job", id}, {"state", kJobRunning}, {"cancel_requested", true}};
}

json Service::OpJobs(const json& request) {
  JobQuery q;
  if (request.contains("device")) {
    q.device = DeviceField(request);
    RequireKnownDevice(q.device);
  }
  if (request.contains("state")) {
    static const std::vector<std::string> states = {kJobQueued, kJobRunning,   kJobDone,
                                                    kJobFailed, kJobCancelled, kJobInterrupted};
    std::string list;
    for (const auto& st : states) list += (list.empty() ? "" : ", ") + st;
    Require(request["state"].is_string(), "'state' must be a string: " + list);
    q.state = request["state"].get<std::string>();
    Require(std::find(states.begin(), states.end(), q.state) != states.end(),
            "unknown job state " + Quote(q.state, 40) + ": " + list);
  }
  if (request.contains("before")) {
    Require(request["before"].is_number_integer() && request["before"].get<int64_t>() >= 1,
            "'before' must be a job id (an integer >= 1): the jobs older than it");
    q.before_id = request["before"].get<int64_t>();
  }
  q.limit = kDefaultJobsListed;
  if (request.contains("limit")) {
    Require(request["limit"].is_number_integer() && request["limit"].get<int64_t>() >= 1 &&
                request["limit"].get<int64_t>() <= kMaxJobsListed,
            "'limit' must be an integer in [1, " + std::to_string(kMaxJobsListed) + "]");
    q.limit = static_cast<int>(request["limit"].get<int64_t>());
  }
  bool more = false;
  const std::vector<JobRecord> found = registry_.Jobs(q, &more);
  json jobs = json::array();
  for (const JobRecord& j : found) {
    json e = {{"job", j.id}, {"kind", j.kind}, {"device", j.device}, {"state", j.state},
              {"created_utc", j.created_utc}, {"updated_utc", j.updated_utc}};
    if (!j.error.empty()) e["error"] = j.error;
    if (j.state == kJobDone && j.calibration_id != 0) e["calibration"] = j.calibration_id;
    jobs.push_back(e);
  }
  {
    // As `job` says: an outcome the registry could not store.
    std::lock_guard<std::mutex> lock(queue_mutex_);
    for (json& e : jobs) {
      const auto u = unrecorded_.find(e["job"].get<int64_t>());
      if (u != unrecorded_.end()) {
        e["state"] = kJobFailed;
        e["error"] = u->second;
      }
    }
  }
  json reply = {{"jobs", jobs}, {"limit", q.limit}, {"more", more}};
  if (more) reply["before"] = found.back().id;  // the next page: the same request with this
  return reply;
}

json Service::OpDevices(const json& request) {
  (void)request;
  json devices = json::array();
  for (const DeviceRecord& d : registry_.Devices())
    devices.push_back({{"device", d.device},
                       {"kind", d.kind},
                       {"current", d.current_id ? json(d.current_id) : json(nullptr)},
                       {"calibrations", d.calibrations},
                       {"latest", d.latest_id ? json(d.latest_id) : json(nullptr)},
                       {"jobs", d.jobs}});
  return {{"devices", devices}};
}

json Service::OpVersion(const json& request) {
  Require(request.contains("calibration"), "'calibration' is missing: the version number (history lists them)");
  const int64_t id = IdOf(request["calibration"], "'calibration' must be an integer (a version number)");
  const auto c = registry_.Calibration(id);
  Require(c.has_value(), "no calibration version " + std::to_string(id) + " in the registry (history lists them)");
  if (request.contains("device")) {
    const std::string device = DeviceField(request);
    Require(c->device == device, "calibration version " + std::to_string(id) + " is of device '" + c->device +
                                     "', not " + Quote(device) + "");
  }
  const auto current = registry_.Current(c->device);
  return {{"device", c->device}, {"calibration", VersionJson(*c, current && current->id == c->id)}};
}

void Service::RequireKnownDevice(const std::string& device) {
  if (registry_.HasDevice(device)) return;
  std::vector<std::string> names;
  for (const DeviceRecord& d : registry_.Devices()) names.push_back(d.device);
  if (names.empty()) throw Error("no device " + Quote(device) + " in the registry: it holds no device yet");
  const std::vector<std::string> near = NearestNames(device, names);
  throw Error("no device " + Quote(device) + " in the registry" +
              (near.empty() ? std::string(" (no known device is near that name)")
                            : "; the nearest known: " + QuotedList(near)) +
              "; `devices` lists all " + std::to_string(names.size()));
}

json Service::OpCurrent(const json& request) {
  const std::string device = DeviceField(request);
  RequireKnownDevice(device);
  const auto c = registry_.Current(device);
  Require(c.has_value(), "device " + Quote(device) + " has no current calibration (approve a version; history lists them)");
  return {{"device", device}, {"calibration", VersionJson(*c, true)}};
}

json Service::OpHistory(const json& request) {
  const std::string device = DeviceField(request);
  RequireKnownDevice(device);
  const auto current = registry_.Current(device);
  json versions = json::array();
  for (const auto& c : registry_.History(device))
    versions.push_back(VersionSummaryJson(c, current && current->id == c.id));
  return {{"device", device}, {"current", current ? json(current->id) : json(nullptr)}, {"versions", versions}};
}

json Service::OpApprove(const json& request) {
  const std::string device = DeviceField(request);
  RequireKnownDevice(device);
  Require(request.contains("calibration"), "'calibration' is missing: the version number to approve");
  const int64_t id = IdOf(request["calibration"], "'calibration' must be an integer (a version number)");
  registry_.Approve(device, id);
  return {{"device", device}, {"current", id}};
}

json Service::OpExport(const json& request) {
  const std::string device = DeviceField(request);
  RequireKnownDevice(device);
  std::optional<CalibrationRecord> c;
  if (request.contains("calibration")) {
    Require(request["calibration"].is_number_integer(), "'calibration' must be an integer (a version number)");
    const int64_t id = request["calibration"].get<int64_t>();
    c = registry_.Calibration(id);
    Require(c.has_value() && c->device == device,
            "device " + Quote(device) + " has no calibration version " + std::to_string(id));
  } else {
    c = registry_.Current(device);
    Require(c.has_value(), "device " + Quote(device) + " has no current calibration: give 'calibration' (a version)");
  }
  Require(request.contains("format") && request["format"].is_string(),
          "'format' is missing: opencv, ros or json");
  const std::string format = request["format"].get<std::string>();
  json reply = {{"device", device}, {"calibration", c->id}, {"format", format}};
  const std::string version = "version " + std::to_string(c->id);
  if (request.contains("camera")) {
    Require(request["camera"].is_string() && (request["camera"] == "left" || request["camera"] == "right"),
            "'camera' must be \"left\" or \"right\" (a stereo version's ROS camera_info)");
    Require(c->kind == "stereo" && format == "ros",
            "'camera' chooses a stereo version's ROS camera_info (format ros); " + version + " is " + c->kind);
  }
  if (format == "json") {
    reply["text"] = VersionJson(*c, false).dump(1);
  } else if (format == "opencv") {
    // camera: its OpenCV YAML; stereo: the stereo YAML (M1 D1 M2 D2 R T E F R1 R2 P1 P2 Q);
    // handeye: the hand-eye YAML. The command line's -o files.
    Require(!c->opencv_yaml.empty(), version + " (" + c->kind + ") has no OpenCV YAML (use json)");
    reply["text"] = c->opencv_yaml;
  } else if (format == "ros") {
    Require(c->kind == "camera" || c->kind == "stereo",
            "format ros is for camera and stereo calibrations; " + version + " is " + c->kind + " (use opencv or json)");
    if (c->kind == "stereo") {
      Require(request.contains("camera"), "a stereo version has two ROS camera_info files: give 'camera', "
                                          "\"left\" or \"right\"");
      const bool left = request["camera"] == "left";
      reply["camera"] = left ? "left" : "right";
      reply["text"] = left ? c->ros_yaml : c->ros_right_yaml;
    } else {
      reply["text"] = c->ros_yaml;
    }
    Require(!reply["text"].get<std::string>().empty(),
            version + " has no ROS camera_info: ROS files are in metres, and its pattern's unit is "
                "not a length (use opencv or json)");
  } else {
    throw Error("unknown format " + Quote(format, 20) + ": opencv, ros or json");
  }
  return reply;
}

namespace {

std::string Hex(const std::string& bytes, size_t max_bytes = 16) {
  std::string out;
  for (size_t i = 0; i < bytes.size() && i < max_bytes; ++i) {
    char hex[3];
    std::snprintf(hex, sizeof(hex), "%02x", static_cast<unsigned char>(bytes[i]));
    out += hex;
  }
  return out;
}

// A request received and not yet answered.
struct Pending {
  std::vector<zmq::message_t> envelope;  // routing id (and REQ's empty delimiter)
  std::string body;
  std::string client;
  std::chrono::steady_clock::time_point received;
};

// ZeroMQ's authentication protocol (ZAP, RFC 27) on inproc://zeromq.zap.01: libzmq asks it
// about every CURVE handshake; it accepts the listed public keys (user id = the key's
// name) and refuses the others, whose connections then carry nothing.
void ZapLoop(zmq::socket_t& zap, const std::atomic<bool>& done, const std::map<std::string, std::string>& keys,
             const std::function<void(const std::string&)>& log) {
  while (!done.load()) {
    zmq::pollitem_t item{static_cast<void*>(zap), 0, ZMQ_POLLIN, 0};
    try {
      if (zmq::poll(&item, 1, std::chrono::milliseconds(100)) == 0) continue;
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      return;
    }
    std::vector<std::string> frames;
    for (;;) {
      zmq::message_t m;
      if (!zap.recv(m, zmq::recv_flags::dontwait)) break;
      frames.push_back(m.to_string());
      if (!m.more()) break;
    }
    if (frames.size() < 6) continue;
    // version, request id, domain, address, routing id, mechanism, credentials...
    const std::string& request_id = frames[1];
    const std::string& address = frames[3];
    const std::string& mechanism = frames[5];
    std::string status = "400", text = "not an authorized key", user;
    if (mechanism == "CURVE" && frames.size() >= 7 && frames[6].size() == 32) {
      char z85[41];
      zmq_z85_encode(z85, reinterpret_cast<const uint8_t*>(frames[6].data()), 32);
      const auto it = keys.find(z85);
      if (it != keys.end()) {
        status = "200";
        text = "OK";
        user = it->second;
      } else if (log) {
        log(UtcNow() + " client=" + address.substr(0, 60) + " refused: CURVE key " + std::string(z85) +
            " is not in --authorized-keys");
      }
    } else if (log) {
      log(UtcNow() + " client=" + address.substr(0, 60) + " refused: mechanism " + mechanism.substr(0, 10) +
          " (the service requires CURVE)");
    }
    const std::string reply[] = {"1.0", request_id, status, text, user, ""};
    for (int i = 0; i < 6; ++i)
      zap.send(zmq::buffer(reply[i]), i < 5 ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
}

}  // namespace

void Service::Serve(const std::atomic<bool>& stop, const std::function<void(const std::string&)>& log_line) {
  std::mutex log_mutex;
  const std::function<void(const std::string&)> log = [&](const std::string& line) {
    if (!log_line) return;
    std::lock_guard<std::mutex> lock(log_mutex);
    log_line(line);
  };
  zmq::context_t context(1);
  const bool curve = !curve_secret_.empty();
  // The ZAP handler must be bound before the socket it guards.
  std::atomic<bool> zap_done{false};
  zmq::socket_t zap(context, zmq::socket_type::rep);
  std::thread zap_thread;
  if (curve) {
    zap.set(zmq::sockopt::linger, 0);
    zap.bind("inproc://zeromq.zap.01");
    zap_thread = std::thread([&] { ZapLoop(zap, zap_done, authorized_keys_, log); });
  }
  struct ZapStop {
    std::atomic<bool>& done;
    std::thread& thread;
    ~ZapStop() {
      done = true;
      if (thread.joinable()) thread.join();
    }
  } zap_stop{zap_done, zap_thread};
  zmq::socket_t socket(context, zmq::socket_type::router);
  socket.set(zmq::sockopt::maxmsgsize, options_.max_message_bytes);
  // What libzmq holds per connection before it stops reading it (the default, 1000
  // messages, is 2 GB of large requests a connection).
  socket.set(zmq::sockopt::rcvhwm, kReceiveHighWaterMark);
  socket.set(zmq::sockopt::linger, 0);
  if (curve) {
    socket.set(zmq::sockopt::curve_server, true);
    socket.set(zmq::sockopt::curve_secretkey, curve_secret_);
    socket.set(zmq::sockopt::zap_domain, "flexvi");
  }
  try {
    socket.bind(options_.bind);
  } catch (const zmq::error_t& e) {
    throw Error("cannot bind " + options_.bind + ": " + e.what());
  }
  // Per client, served in turn by deficit round robin: each turn adds kServeQuantum bytes
  // to a waiting client's credit, and a request is answered once the credit covers its
  // size, so that a client of 1 MiB requests gets 1/16 of the turns of a client of pings.
  struct ClientQueue {
    std::deque<Pending> requests;
    size_t bytes = 0;   // of the requests waiting
    size_t credit = 0;  // bytes it may be served
  };
  std::map<std::string, ClientQueue> queues;
  size_t waiting = 0, queued_bytes = 0;
  const auto answer = [&](Pending& p, const std::string& reply, const std::string& op, const char* outcome) {
    for (auto& frame : p.envelope)
      socket.send(zmq::buffer(frame.data(), frame.size()), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
    socket.send(zmq::buffer(reply), zmq::send_flags::dontwait);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - p.received).count();
    char line[200];
    std::snprintf(line, sizeof(line), " client=%s op=%s ms=%.1f %s", p.client.substr(0, 64).c_str(), op.c_str(), ms,
                  outcome);
    log(UtcNow() + line);
  };
  while (!stop.load()) {
    zmq::pollitem_t item{static_cast<void*>(socket), 0, ZMQ_POLLIN, 0};
    try {
      zmq::poll(&item, 1, std::chrono::milliseconds(waiting > 0 ? 0 : 100));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      throw Error(std::string("the service's socket failed: ") + e.what());
    }
    // Take in what has arrived (at most a batch, of messages and of bytes, so that
    // answering keeps pace: 512 requests of 1 MiB took seconds to take in, a ping waiting
    // behind them).
    size_t taken_bytes = 0;
    for (int n = 0; n < 512 && taken_bytes < kIntakeBytes && (item.revents & ZMQ_POLLIN);
         ++n) {
      std::vector<zmq::message_t> frames;
      for (;;) {
        zmq::message_t m;
        if (!socket.recv(m, zmq::recv_flags::dontwait)) break;
        const bool more = m.more();
        if (frames.size() < 8) frames.push_back(std::move(m));  // a longer envelope is cut
        if (!more) break;
      }
      if (frames.empty()) break;
      if (frames.size() < 2) continue;  // no routing id: nothing to answer
      Pending p;
      p.received = std::chrono::steady_clock::now();
      if (curve) {
        const char* user = nullptr;
        try {
          user = frames.back().gets("User-Id");
        } catch (const zmq::error_t&) {
        }
        p.client = std::string("key:") + (user ? user : "?");
      } else {
        p.client = Hex(frames[0].to_string());
      }
      p.body = frames.back().to_string();
      taken_bytes += p.body.size();
      frames.pop_back();
      p.envelope = std::move(frames);
      const size_t size = p.body.size();
      if (size > options_.max_request_bytes) {
        // Answered at once (its error says the limit), without taking a place in a queue.
        std::string op;
        bool ok = false;
        answer(p, Handle(p.body, &op, &ok, p.client), op, "error");
        continue;
      }
      ClientQueue& q = queues[p.client];
      std::string why;
      if (q.requests.size() >= static_cast<size_t>(options_.client_queue)) {
        why = "this client has " + std::to_string(q.requests.size()) +
              " requests waiting, the limit (--client-queue)";
      } else if (q.bytes + size > options_.client_queue_bytes) {
        why = "this client has " + std::to_string(q.bytes >> 10) +
              " KiB of requests waiting, the limit " +
              std::to_string(options_.client_queue_bytes >> 10) + " KiB";
      } else if (queued_bytes + size > options_.max_queued_bytes) {
        why = std::to_string(queued_bytes >> 10) +
              " KiB of requests are waiting, the service's limit " +
              std::to_string(options_.max_queued_bytes >> 10) + " KiB";
      }
      if (!why.empty()) {
        // Refused at once, before any parsing beyond the id (of a small request only:
        // parsing a large one costs what answering it would).
        json reply = BusyReply(why);
        if (q.requests.empty()) queues.erase(p.client);
        if (size <= kIdParseBytes) {
          const json request = json::parse(p.body, nullptr, false);
          if (request.is_object() && request.contains("id") &&
              RepeatableId(request["id"]))
            reply["id"] = request["id"];
        }
        answer(p, reply.dump(-1, ' ', false, json::error_handler_t::replace), "?", "busy");
        continue;
      }
      q.bytes += size;
      queued_bytes += size;
      q.requests.push_back(std::move(p));
      ++waiting;
    }
    // A turn: credit to each waiting client, and its next request once the credit covers
    // it.
    for (auto it = queues.begin(); it != queues.end();) {
      ClientQueue& q = it->second;
      q.credit += kServeQuantum;
      if (!q.requests.empty() && q.requests.front().body.size() <= q.credit) {
        Pending p = std::move(q.requests.front());
        q.requests.pop_front();
        --waiting;
        q.credit -= p.body.size();
        q.bytes -= p.body.size();
        queued_bytes -= p.body.size();
        std::string op;
        bool ok = false, busy = false;
        const std::string reply = Handle(p.body, &op, &ok, p.client, &busy);
        answer(p, reply, op, busy ? "busy" : ok ? "ok" : "error");
      }
      it = q.requests.empty() ? queues.erase(it) : std::next(it);
    }
  }
}

ShutdownSummary Service::Shutdown(double grace_s) {
  // The grace period holds from the call on, whatever the registry or the workers do. Jobs
  // may finish until shortly before its end; then they are told to stop and have the rest
  // of it to reach their next progress point.
  const double grace = std::isfinite(grace_s) ? std::max(0.0, grace_s) : 0.0;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(grace));
  const auto stop_at = deadline - std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(std::min(1.0, grace / 2)));
  ShutdownSummary summary;
  std::vector<int64_t> queued;
  int running_at_start = 0;
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stopping_ = true;
    queued.assign(queue_.begin(), queue_.end());
    queue_.clear();
    for (const int64_t id : queued) ForgetLiveLocked(id);
    running_at_start = running_;
  }
  queue_cv_.notify_all();
  summary.interrupted_queued = static_cast<int>(queued.size());
  // The queued jobs are marked on a thread of their own: a registry write may wait on a lock
  // (another program's, or a stuck worker's). What it does not mark, the next start does.
  queued_marked_ = queued.empty();
  if (!queued.empty())
    shutdown_marker_ = std::thread([this, queued] {
      for (const int64_t id : queued) {
        try {
          registry_.SetJobState(id, kJobInterrupted);
        } catch (const Error&) {
          // The registry cannot be written: the next start marks the job interrupted.
        }
      }
      {
        std::lock_guard<std::mutex> lock(queue_mutex_);
        queued_marked_ = true;
      }
      idle_cv_.notify_all();
    });
  std::unique_lock<std::mutex> lock(queue_mutex_);
  const auto idle = [this] { return running_ == 0 && queued_marked_; };
  idle_cv_.wait_until(lock, stop_at, idle);
  summary.interrupted_running = running_;
  summary.finished = running_at_start - running_;
  for (auto& [id, live] : live_) {
    live->shutdown = true;
    live->cancel = true;
  }
  idle_cv_.wait_until(lock, deadline, idle);
  if (idle()) {
    lock.unlock();
    if (shutdown_marker_.joinable()) shutdown_marker_.join();
    return summary;
  }
  // A worker that does not stop (a read that never returns, a registry write that waits on
  // a lock, a solver that never reaches a progress point) must not keep the process alive.
  // Its job stays `running` in the registry, which the stuck worker may hold; the next start
  // marks it interrupted, as after kill -9.
  summary.abandoned = running_;
  summary.left_behind = true;
  return summary;
}

}  // namespace flexvi
