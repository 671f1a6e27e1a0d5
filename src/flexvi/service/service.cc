#include "flexvi/service/service.h"

#include "flexvi/service/capture_job.h"

#include <chrono>
#include <cstdio>
#include <new>
#include <regex>

#include <opencv2/core.hpp>
#include <zmq.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/text.h"

using nlohmann::json;

namespace flexvi {

namespace {

const ServeOptions& Checked(const ServeOptions& o) {
  o.Check();
  return o;
}

int64_t JobIdField(const json& request) {
  Require(request.contains("job"), "'job' is missing (the id calibrate returned)");
  Require(request["job"].is_number_integer(), "'job' must be an integer");
  return request["job"].get<int64_t>();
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

json VersionJson(const CalibrationRecord& c, bool is_current) {
  return {{"version", c.id},
          {"device", c.device},
          {"kind", c.kind},
          {"job", c.job_id},
          {"created_utc", c.created_utc},
          {"tool_version", c.tool_version},
          {"current", is_current},
          {"inputs", ParseStored(c.inputs_json)},
          {"options", ParseStored(c.options_json)},
          {"uncertainty", ParseStored(c.uncertainty_json)},
          {"result", ParseStored(c.result_json)}};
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
  RequireLocalEndpoint(bind);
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
              "ipc://PATH): other machines could reach the service, which needs CURVE authentication, "
              "not implemented yet");
}

Service::Service(const ServeOptions& options)
    : options_(Checked(options)), roots_(ImageRoots::FromFolders(options.image_roots)), registry_(options.db) {
  interrupted_at_start_ = registry_.MarkUnfinishedInterrupted();
  for (int i = 0; i < options_.workers; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

Service::~Service() {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stopping_ = true;
    for (auto& [id, live] : live_) live->cancel = true;
  }
  queue_cv_.notify_all();
  for (auto& t : workers_) t.join();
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
    std::lock_guard<std::mutex> lock(queue_mutex_);
    --running_;
    live_.erase(id);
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
    CalibrationRecord record = request.value("op", "") == "capture" ? RunCaptureJob(request, roots_, context)
                                                                    : RunCalibrationJob(request, roots_, context);
    record.job_id = id;
    registry_.AddCalibration(record, request.value("approve", false));
    return;
  } catch (...) {
    const std::string text = FailureText(std::current_exception());
    const bool cancelled = live->cancel.load();
    try {
      registry_.SetJobState(id, cancelled ? kJobCancelled : kJobFailed, cancelled ? "" : text);
    } catch (...) {
      // The registry cannot be written (disk full, read-only): the client still learns
      // what happened while this process lives.
      std::lock_guard<std::mutex> lock(live->mutex);
      live->unrecorded = (cancelled ? std::string("cancelled") : text) + "; the registry could not record it: " +
                         FailureText(std::current_exception());
    }
  }
}

std::string Service::Handle(const std::string& text, std::string* op, bool* ok) {
  if (op) *op = "?";
  if (ok) *ok = false;
  json request;
  json reply;
  try {
    Require(text.size() <= options_.max_request_bytes,
            "the request has " + std::to_string(text.size()) + " bytes, over the limit of " +
                std::to_string(options_.max_request_bytes));
    request = json::parse(text, nullptr, false);
    Require(!request.is_discarded(), "the request is not JSON");
    Require(request.is_object(), "the request must be a JSON object");
    reply = Dispatch(request, op);
    reply["ok"] = true;
    if (ok) *ok = true;
  } catch (...) {
    reply = {{"ok", false}, {"error", FailureText(std::current_exception())}};
  }
  if (request.is_object() && request.contains("id")) {
    const json& id = request["id"];
    if ((id.is_string() && id.get<std::string>().size() <= 100) || id.is_number_integer()) reply["id"] = id;
  }
  return reply.dump(-1, ' ', false, json::error_handler_t::replace);
}

json Service::Dispatch(const json& request, std::string* op_out) {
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
  if (op == "calibrate" || op == "capture") return OpCalibrate(request);
  if (op == "job") return OpJob(request);
  if (op == "cancel") return OpCancel(request);
  if (op == "current") return OpCurrent(request);
  if (op == "history") return OpHistory(request);
  if (op == "approve") return OpApprove(request);
  if (op == "export") return OpExport(request);
  throw Error("unknown op '" + op.substr(0, 40) +
              "': ping, calibrate, capture, job, cancel, current, history, approve or export");
}

json Service::OpCalibrate(const json& request) {
  // `capture` (capture_job.h): views from a camera, then a camera calibration, one job.
  const bool capture = request["op"] == "capture";
  if (capture) CheckCaptureRequest(request, roots_);
  else CheckCalibrateRequest(request, roots_);
  const int64_t id = registry_.AddJob(capture ? "camera" : request["kind"].get<std::string>(),
                                      request["device"].get<std::string>(), request.dump());
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    live_[id] = std::make_shared<LiveJob>();
    queue_.push_back(id);
  }
  queue_cv_.notify_one();
  return {{"job", id}, {"state", kJobQueued}};
}

json Service::OpJob(const json& request) {
  const int64_t id = JobIdField(request);
  const auto job = registry_.Job(id);
  Require(job.has_value(), "no job " + std::to_string(id));
  json reply = {{"job", id}, {"kind", job->kind}, {"device", job->device}, {"state", job->state},
                {"created_utc", job->created_utc}, {"updated_utc", job->updated_utc}};
  if (!job->error.empty()) reply["error"] = job->error;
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
      live_.erase(id);
      registry_.SetJobState(id, kJobCancelled);
      return {{"job", id}, {"state", kJobCancelled}};
    }
  }
  // Running: it stops at its next progress point (between images, before and after the
  // solve); the state says cancelled once it has.
  return {{"job", id}, {"state", kJobRunning}, {"cancel_requested", true}};
}

json Service::OpCurrent(const json& request) {
  const std::string device = DeviceField(request);
  const auto c = registry_.Current(device);
  Require(c.has_value(), "device '" + device + "' has no current calibration (approve a version; history lists them)");
  return {{"device", device}, {"calibration", VersionJson(*c, true)}};
}

json Service::OpHistory(const json& request) {
  const std::string device = DeviceField(request);
  const auto current = registry_.Current(device);
  json versions = json::array();
  for (const auto& c : registry_.History(device)) versions.push_back(VersionJson(c, current && current->id == c.id));
  return {{"device", device}, {"current", current ? json(current->id) : json(nullptr)}, {"versions", versions}};
}

json Service::OpApprove(const json& request) {
  const std::string device = DeviceField(request);
  Require(request.contains("calibration"), "'calibration' is missing: the version number to approve");
  Require(request["calibration"].is_number_integer(), "'calibration' must be an integer (a version number)");
  const int64_t id = request["calibration"].get<int64_t>();
  registry_.Approve(device, id);
  return {{"device", device}, {"current", id}};
}

json Service::OpExport(const json& request) {
  const std::string device = DeviceField(request);
  std::optional<CalibrationRecord> c;
  if (request.contains("calibration")) {
    Require(request["calibration"].is_number_integer(), "'calibration' must be an integer (a version number)");
    const int64_t id = request["calibration"].get<int64_t>();
    c = registry_.Calibration(id);
    Require(c.has_value() && c->device == device,
            "device '" + device + "' has no calibration version " + std::to_string(id));
  } else {
    c = registry_.Current(device);
    Require(c.has_value(), "device '" + device + "' has no current calibration: give 'calibration' (a version)");
  }
  Require(request.contains("format") && request["format"].is_string(),
          "'format' is missing: opencv, ros or json");
  const std::string format = request["format"].get<std::string>();
  json reply = {{"device", device}, {"calibration", c->id}, {"format", format}};
  if (format == "json") {
    reply["text"] = VersionJson(*c, false).dump(1);
  } else if (format == "opencv" || format == "ros") {
    Require(c->kind == "camera", "format " + format + " is for camera calibrations; version " +
                                     std::to_string(c->id) + " is " + c->kind + " (use json)");
    reply["text"] = format == "opencv" ? c->opencv_yaml : c->ros_yaml;
  } else {
    throw Error("unknown format '" + format.substr(0, 20) + "': opencv, ros or json");
  }
  return reply;
}

void Service::Serve(const std::atomic<bool>& stop, const std::function<void(const std::string&)>& log) {
  zmq::context_t context(1);
  zmq::socket_t socket(context, zmq::socket_type::router);
  socket.set(zmq::sockopt::maxmsgsize, options_.max_message_bytes);
  socket.set(zmq::sockopt::linger, 0);
  try {
    socket.bind(options_.bind);
  } catch (const zmq::error_t& e) {
    throw Error("cannot bind " + options_.bind + ": " + e.what());
  }
  while (!stop.load()) {
    zmq::pollitem_t item{static_cast<void*>(socket), 0, ZMQ_POLLIN, 0};
    try {
      zmq::poll(&item, 1, std::chrono::milliseconds(100));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      throw Error(std::string("the service's socket failed: ") + e.what());
    }
    if (!(item.revents & ZMQ_POLLIN)) continue;
    std::vector<zmq::message_t> frames;
    for (;;) {
      zmq::message_t m;
      if (!socket.recv(m, zmq::recv_flags::dontwait)) break;
      const bool more = m.more();
      if (frames.size() < 8) frames.push_back(std::move(m));  // a longer envelope is cut
      if (!more) break;
    }
    if (frames.size() < 2) continue;  // no routing id: nothing to answer
    const auto start = std::chrono::steady_clock::now();
    std::string op;
    bool ok = false;
    const std::string body = frames.back().to_string();
    const std::string reply = Handle(body, &op, &ok);
    // The envelope back as it came (routing id, and REQ's empty delimiter), then the reply.
    for (size_t i = 0; i + 1 < frames.size(); ++i)
      socket.send(zmq::buffer(frames[i].data(), frames[i].size()), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
    socket.send(zmq::buffer(reply), zmq::send_flags::dontwait);
    if (log) {
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      std::string client;
      for (unsigned char ch : frames[0].to_string()) {
        char hex[3];
        std::snprintf(hex, sizeof(hex), "%02x", ch);
        client += hex;
      }
      char line[160];
      std::snprintf(line, sizeof(line), " client=%s op=%s ms=%.1f ", client.substr(0, 32).c_str(), op.c_str(), ms);
      log(UtcNow() + line + (ok ? "ok" : "error"));
    }
  }
}

}  // namespace flexvi
