#include "flexvi/service/curve_keys.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <sstream>

#include <zmq.h>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"

namespace fs = std::filesystem;

namespace flexvi {

namespace {

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

// The `name = value` lines of a key file (comments with #).
std::map<std::string, std::string> KeyFileFields(const std::string& text, const std::string& path) {
  std::map<std::string, std::string> out;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    line = Trim(line);
    if (line.empty() || line[0] == '#') continue;
    const size_t eq = line.find('=');
    Require(eq != std::string::npos, path + " line " + std::to_string(number) +
                                         " is not 'public-key = KEY' or 'secret-key = KEY': not a flexvi key file");
    out[Trim(line.substr(0, eq))] = Trim(line.substr(eq + 1));
  }
  return out;
}

std::string ReadKeyText(const std::string& path) {
  std::error_code ec;
  Require(fs::is_regular_file(path, ec), "the key file " + path + " does not exist or is not a regular file");
  Require(fs::file_size(path, ec) < 65536, "the key file " + path + " is too large to be a key file");
  return ReadOwnFile(path, ReadLimit{1 << 16, "a key file"});
}

void WriteExclusive(const std::string& path, const std::string& text, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
  if (fd < 0) {
    const int e = errno;
    throw Error(e == EEXIST ? path + " exists: keys are never overwritten (remove it first, or choose another name)"
                            : "cannot create " + path + ": " + std::strerror(e));
  }
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = errno;
      ::close(fd);
      ::unlink(path.c_str());
      throw Error("cannot write " + path + ": " + std::strerror(e));
    }
    done += static_cast<size_t>(n);
  }
  ::fchmod(fd, mode);  // the umask may have narrowed it; never widens the secret's 0600
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  if (!synced) {
    ::unlink(path.c_str());
    throw Error("cannot write " + path + ": " + std::strerror(errno));
  }
}

}  // namespace

bool CurveAvailable() { return zmq_has("curve") == 1; }

void RequireZ85Key(const std::string& key, const std::string& what) {
  uint8_t bytes[32];
  Require(key.size() == 40 && zmq_z85_decode(bytes, key.c_str()) != nullptr,
          what + " is not a CURVE key (40 characters of ZeroMQ's Z85 text, as flexvi keygen writes)");
}

CurveKeyPair GenerateCurveKeyPair() {
  Require(CurveAvailable(), "this libzmq was built without CURVE (zmq_has(\"curve\") is false): no keys, no "
                            "encrypted service");
  char pub[41], sec[41];
  Require(zmq_curve_keypair(pub, sec) == 0, std::string("zmq_curve_keypair failed: ") + zmq_strerror(zmq_errno()));
  return {pub, sec};
}

void WriteCurveKeyPair(const std::string& prefix, const CurveKeyPair& keys) {
  RequireZ85Key(keys.public_key, "the public key");
  RequireZ85Key(keys.secret_key, "the secret key");
  Require(!prefix.empty(), "the key pair needs a name (PREFIX: PREFIX.key and PREFIX.key_secret)");
  const std::string pub = prefix + ".key", sec = prefix + ".key_secret";
  std::error_code ec;
  for (const auto& p : {pub, sec})
    Require(!fs::exists(fs::symlink_status(p, ec)),
            p + " exists: keys are never overwritten (remove it first, or choose another name)");
  const std::string pub_text = "# flexvi CURVE public key (ZeroMQ Z85). Give it to the other side: a client's goes in\n"
                               "# the service's --authorized-keys, the service's is a client's --server-key.\n"
                               "public-key = " + keys.public_key + "\n";
  const std::string sec_text = "# flexvi CURVE secret key: keep it private (mode 0600). Its public half is " + pub + ".\n"
                               "public-key = " + keys.public_key + "\n"
                               "secret-key = " + keys.secret_key + "\n";
  WriteExclusive(sec, sec_text, 0600);
  try {
    WriteExclusive(pub, pub_text, 0644);
  } catch (...) {
    ::unlink(sec.c_str());
    throw;
  }
}

CurveKeyPair ReadCurveSecretFile(const std::string& path) {
  struct stat st {};
  Require(::stat(path.c_str(), &st) == 0, "the secret key file " + path + " cannot be read: " + std::strerror(errno));
  char mode[8];
  std::snprintf(mode, sizeof(mode), "%04o", static_cast<unsigned>(st.st_mode & 07777));
  Require((st.st_mode & 077) == 0, "the secret key file " + path + " is readable by others (mode " + mode +
                                       "): chmod 600 " + path);
  const auto fields = KeyFileFields(ReadKeyText(path), path);
  Require(fields.count("secret-key") && fields.count("public-key"),
          path + " is not a secret key file (no 'secret-key = ' line; flexvi keygen writes PREFIX.key_secret)");
  CurveKeyPair keys{fields.at("public-key"), fields.at("secret-key")};
  RequireZ85Key(keys.public_key, "the public key in " + path);
  RequireZ85Key(keys.secret_key, "the secret key in " + path);
  return keys;
}

std::string ReadCurvePublicFile(const std::string& path) {
  const auto fields = KeyFileFields(ReadKeyText(path), path);
  Require(fields.count("public-key"), path + " is not a key file (no 'public-key = ' line)");
  RequireZ85Key(fields.at("public-key"), "the public key in " + path);
  return fields.at("public-key");
}

std::map<std::string, std::string> ReadAuthorizedKeys(const std::string& file_or_folder) {
  std::map<std::string, std::string> keys;
  std::error_code ec;
  if (fs::is_directory(file_or_folder, ec)) {
    for (const auto& entry : fs::directory_iterator(file_or_folder, ec)) {
      if (entry.path().extension() != ".key" || !entry.is_regular_file()) continue;
      keys[ReadCurvePublicFile(entry.path().string())] = entry.path().stem().string();
    }
    Require(!ec, "cannot list " + file_or_folder + ": " + ec.message());
  } else {
    const std::string text = ReadKeyText(file_or_folder);
    std::istringstream in(text);
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      line = Trim(line);
      if (line.empty() || line[0] == '#') continue;
      std::string key, name;
      if (line.rfind("public-key", 0) == 0 && line.find('=') != std::string::npos) {
        key = Trim(line.substr(line.find('=') + 1));
        name = "key" + std::to_string(number);
      } else {
        const size_t space = line.find_first_of(" \t");
        key = line.substr(0, space);
        name = space == std::string::npos ? "line" + std::to_string(number) : Trim(line.substr(space));
      }
      Require(line.rfind("secret-key", 0) != 0, file_or_folder + " line " + std::to_string(number) +
                                                    " holds a secret key: list public keys only");
      RequireZ85Key(key, file_or_folder + " line " + std::to_string(number));
      keys[key] = name;
    }
  }
  Require(!keys.empty(), "--authorized-keys " + file_or_folder +
                             " lists no public key (a file of keys, one a line, or a folder of *.key files)");
  return keys;
}

}  // namespace flexvi
