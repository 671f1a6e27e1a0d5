// ZeroMQ CURVE keys for `flexvi serve` and its clients (docs/service.md, Security): a key
// pair is two files, PREFIX.key (the public key: give it to the other side) and
// PREFIX.key_secret (public and secret key; mode 0600, readable by its owner only). Keys
// are ZeroMQ's Z85 text (40 characters for 32 bytes). An authorized-keys list is a file
// of public keys (one a line, as `KEY [name]` or a `public-key = KEY` line) or a folder
// of public key files (`*.key`, named by their stem).
#pragma once

#include <map>
#include <string>

namespace flexvi {

struct CurveKeyPair {
  std::string public_key;  // Z85, 40 characters
  std::string secret_key;  // Z85, 40 characters
};

// Whether this libzmq was built with CURVE (zmq_has("curve")).
bool CurveAvailable();

// A fresh key pair (zmq_curve_keypair). Throws flexvi::Error when libzmq has no CURVE.
CurveKeyPair GenerateCurveKeyPair();

// Writes PREFIX.key (mode 0644) and PREFIX.key_secret (mode 0600 from its creation).
// Throws flexvi::Error, writing nothing, when either exists (keys are never overwritten)
// or the folder cannot be written.
void WriteCurveKeyPair(const std::string& prefix, const CurveKeyPair& keys);

// Reads a secret key file. Throws flexvi::Error when it is missing, malformed, or
// readable by group or others (chmod 600).
CurveKeyPair ReadCurveSecretFile(const std::string& path);

// The public key in a public (or secret) key file. Throws flexvi::Error.
std::string ReadCurvePublicFile(const std::string& path);

// Public key (Z85) -> name, from a file or a folder as above. Throws flexvi::Error when it
// cannot be read, a key is malformed, or it lists no key.
std::map<std::string, std::string> ReadAuthorizedKeys(const std::string& file_or_folder);

// Throws flexvi::Error unless `key` is 40 characters of valid Z85 (`what` names it).
void RequireZ85Key(const std::string& key, const std::string& what);

}  // namespace flexvi
