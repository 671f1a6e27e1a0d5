// The client side of `flexvi serve`'s protocol (docs/service.md), for `flexvi client` and
// other C++ callers.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "flexvi/service/curve_keys.h"

namespace flexvi {

// A client's CURVE keys, for a service started with --curve-secret.
struct ClientCurveKeys {
  std::string server_public_key;  // the service's public key (its PREFIX.key)
  CurveKeyPair client;            // this client's key pair (listed in the service's --authorized-keys)
};

// Sends one request (a JSON object; "version" is added when absent, and a fresh "id") to
// `server` over a DEALER socket and returns the reply. Throws flexvi::Error when no reply
// comes within `timeout_s` seconds, or the reply is not a JSON object with "ok". With
// `keys`, the connection is CURVE-encrypted (a service that refuses the key never answers:
// the timeout's error then says so).
nlohmann::json ServiceRequest(const std::string& server, nlohmann::json request, double timeout_s = 30.0,
                              const ClientCurveKeys* keys = nullptr);

// Polls `job` with ServiceRequest until it is neither queued nor running, or `timeout_s`
// passes (then throws flexvi::Error); returns the last `job` reply.
nlohmann::json WaitForJob(const std::string& server, int64_t job, double timeout_s,
                          const ClientCurveKeys* keys = nullptr);

}  // namespace flexvi
