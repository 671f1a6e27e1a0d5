// The calibration registry of `flexvi serve`: one SQLite file (WAL mode) holding the jobs
// submitted to the service and the calibrations they produced. A calibration is a version:
// once written it is never changed or deleted (the schema's triggers refuse it), and it
// records its inputs' content hashes, the options, the tool version, the uncertainty and
// the time. Each device has a `current` pointer, moved by Approve (or by a calibration
// submitted with approve). The schema carries its version (table schema_version) and is
// migrated forward on open; a database of a newer schema than this build knows is refused.
//
// Every write is one SQLite transaction: a process killed at any moment (SIGKILL, power
// cut) leaves every committed version whole and the file consistent. Thread-safe: calls
// are serialised on one connection. Errors (a read-only file, a full disk, a file that is
// not a database) are flexvi::Error with one line saying which file and what to do.
#pragma once

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;

namespace flexvi {

// Job states (the protocol's names).
inline constexpr const char* kJobQueued = "queued";
inline constexpr const char* kJobRunning = "running";
inline constexpr const char* kJobDone = "done";
inline constexpr const char* kJobFailed = "failed";
inline constexpr const char* kJobCancelled = "cancelled";
inline constexpr const char* kJobInterrupted = "interrupted";

struct JobRecord {
  int64_t id = 0;
  std::string kind;          // camera | stereo | handeye
  std::string device;
  std::string state;         // kJob*
  std::string request_json;  // the calibrate request as received
  std::string error;         // failed: the error's one-line text
  int64_t calibration_id = 0;  // done: the version it produced
  std::string created_utc, updated_utc;  // ISO 8601, UTC
};

struct CalibrationRecord {
  int64_t id = 0;            // the version's number (set by AddCalibration)
  std::string device;
  std::string kind;
  int64_t job_id = 0;
  std::string inputs_json;   // [{"path": ..., "fnv1a64": ..., "bytes": ...}, ...]
  std::string options_json;  // the options as applied
  std::string tool_version;  // e.g. "flexvi 0.1.0"
  std::string uncertainty_json;  // std devs and how they were computed
  std::string result_json;   // the result (protocol view)
  // camera: OpenCV FileStorage YAML; stereo: the OpenCV stereo YAML (M1 D1 ... Q);
  // handeye: the hand-eye YAML (`flexvi calibrate handeye -o`'s file)
  std::string opencv_yaml;
  std::string ros_yaml;        // camera: ROS camera_info YAML; stereo: the left camera's; else empty
  std::string ros_right_yaml;  // stereo: the right camera's ROS camera_info YAML; else empty
  std::string created_utc;   // set by AddCalibration
};

// One device the registry knows (it has a version or a job), for the `devices` op.
struct DeviceRecord {
  std::string device;
  std::string kind;            // its newest version's kind, else its newest job's
  int64_t current_id = 0;      // the version in force; 0: none approved
  int64_t calibrations = 0;    // versions filed
  int64_t latest_id = 0;       // its newest version; 0: none
  int64_t jobs = 0;            // jobs submitted for it
};

// Which jobs Registry::Jobs returns.
struct JobQuery {
  std::string device;          // empty: every device
  std::string state;           // empty: every state (else a kJob* name)
  int64_t before_id = 0;       // > 0: only jobs older than this one (paging)
  int limit = 100;             // at most this many, newest first
};

class Registry {
 public:
  static constexpr int kSchemaVersion = 3;

  // Opens (creating when absent) and migrates `path`. Throws flexvi::Error when it cannot
  // be opened for writing, is not a flexvi registry, or has a newer schema.
  explicit Registry(const std::string& path);
  ~Registry();
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  const std::string& path() const { return path_; }
  int SchemaVersion();
  std::string JournalMode();  // "wal"
  // PRAGMA query_only on the connection: every later write fails as on a read-only file
  // (SQLITE_READONLY, the same error text), reads go on. How the tests make the database
  // read-only while the service runs (a read-only remount needs privileges).
  void SetQueryOnly(bool query_only);
  // PRAGMA integrity_check's text ("ok" for a sound file).
  std::string IntegrityCheck();

  int64_t AddJob(const std::string& kind, const std::string& device, const std::string& request_json);
  // Moves a job to `state` with `error` (failed). Throws flexvi::Error for no such job.
  void SetJobState(int64_t job_id, const std::string& state, const std::string& error = "");
  std::optional<JobRecord> Job(int64_t job_id);
  // Jobs matching `query`, newest first; `*more` (optional) says whether older ones
  // matching it were left out by the limit.
  std::vector<JobRecord> Jobs(const JobQuery& query, bool* more = nullptr);
  // At start-up: every job left queued or running by an earlier process becomes
  // interrupted. Returns how many.
  int MarkUnfinishedInterrupted();

  // Stores a new version (id and time filled in) and, in the same transaction, marks its
  // job (record.job_id, when not 0) done, and moves the device's current pointer when
  // `make_current`. Returns the version's id.
  int64_t AddCalibration(CalibrationRecord record, bool make_current);
  std::optional<CalibrationRecord> Calibration(int64_t id);
  // The version in force for `device`, if any.
  std::optional<CalibrationRecord> Current(const std::string& device);
  // Every version of `device`, oldest first.
  std::vector<CalibrationRecord> History(const std::string& device);
  // Every device with a version or a job, by name.
  std::vector<DeviceRecord> Devices();
  // Whether `device` has a version or a job.
  bool HasDevice(const std::string& device);
  // Makes version `calibration_id` current for its device. Throws flexvi::Error for no
  // such version or one of another device than `device`.
  void Approve(const std::string& device, int64_t calibration_id);

 private:
  void Exec(const std::string& sql);
  void Migrate();
  std::string path_;
  sqlite3* db_ = nullptr;
  std::mutex mutex_;
};

// The schema's migrations: element i takes the schema from version i to i + 1 (SQL text).
// Never edit one that has shipped: add another.
const std::vector<std::string>& RegistryMigrations();

// The Levenshtein distance of two strings (bytes): what a misspelt name is nearest to.
size_t EditDistance(const std::string& a, const std::string& b);
// Up to `max_count` of `names` nearest to `name` by EditDistance (ties by name), only those
// within half of the longer name's length (farther ones are no hint).
std::vector<std::string> NearestNames(const std::string& name, const std::vector<std::string>& names,
                                      size_t max_count = 3);

// The current UTC time as ISO 8601 with milliseconds ("2026-12-15T02:10:00.123Z").
std::string UtcNow();

}  // namespace flexvi
