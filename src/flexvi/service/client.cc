#include "flexvi/service/client.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

#include <zmq.hpp>

#include "flexvi/core/error.h"
#include "flexvi/service/service.h"

using nlohmann::json;

namespace flexvi {

json ServiceRequest(const std::string& server, json request, double timeout_s, const ClientCurveKeys* keys) {
  Require(request.is_object(), "a request is a JSON object");
  Require(timeout_s > 0 && timeout_s <= 86400, "the timeout must be in (0, 86400] seconds");
  static std::atomic<int64_t> counter{0};
  if (!request.contains("version")) request["version"] = kProtocolVersion;
  const std::string id = "c" + std::to_string(::getpid()) + "-" + std::to_string(++counter);
  request["id"] = id;
  zmq::context_t context(1);
  zmq::socket_t socket(context, zmq::socket_type::dealer);
  socket.set(zmq::sockopt::linger, 0);
  if (keys) {
    RequireZ85Key(keys->server_public_key, "the server key");
    socket.set(zmq::sockopt::curve_serverkey, keys->server_public_key);
    socket.set(zmq::sockopt::curve_publickey, keys->client.public_key);
    socket.set(zmq::sockopt::curve_secretkey, keys->client.secret_key);
  }
  try {
    socket.connect(server);
  } catch (const zmq::error_t& e) {
    throw Error("cannot connect to " + server + ": " + e.what());
  }
  const std::string text = request.dump();
  const auto no_reply = [&] {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%g", timeout_s);
    return Error("no reply from " + server + " within " + buf + " s: is flexvi serve running there" +
                 (keys ? ", with this --server-key, and is this client's public key in its --authorized-keys?"
                       : " (a service with CURVE answers only clients with --server-key and --curve-secret)?"));
  };
  // A DEALER whose handshake was refused (CURVE) has no peer: even the send would wait.
  socket.set(zmq::sockopt::sndtimeo, static_cast<int>(std::max(1.0, timeout_s * 1000)));
  if (!socket.send(zmq::message_t(), zmq::send_flags::sndmore) || !socket.send(zmq::buffer(text), zmq::send_flags::none))
    throw no_reply();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    zmq::pollitem_t item{static_cast<void*>(socket), 0, ZMQ_POLLIN, 0};
    if (left.count() <= 0 || zmq::poll(&item, 1, left) == 0) throw no_reply();
    zmq::message_t last;
    for (;;) {
      zmq::message_t m;
      if (!socket.recv(m, zmq::recv_flags::dontwait)) break;
      const bool more = m.more();
      last = std::move(m);
      if (!more) break;
    }
    const json reply = json::parse(last.to_string(), nullptr, false);
    Require(reply.is_object() && reply.contains("ok"), "the reply from " + server + " is not a flexvi serve reply");
    if (reply.value("id", json()) == id) return reply;
  }
}

json WaitForJob(const std::string& server, int64_t job, double timeout_s, const ClientCurveKeys* keys) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    json reply = ServiceRequest(server, {{"op", "job"}, {"job", job}}, 30.0, keys);
    const std::string state = reply.value("state", "");
    if (!reply["ok"].get<bool>() || (state != "queued" && state != "running")) return reply;
    Require(std::chrono::steady_clock::now() < deadline,
            "job " + std::to_string(job) + " is still " + state + " after the --wait limit");
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
}

}  // namespace flexvi
