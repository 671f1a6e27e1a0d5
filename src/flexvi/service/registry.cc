#include "flexvi/service/registry.h"

#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <utility>

#include "flexvi/core/error.h"

namespace flexvi {

const std::vector<std::string>& RegistryMigrations() {
  static const std::vector<std::string> migrations = {
      // 1: jobs, immutable calibration versions, a current pointer per device.
      R"sql(
CREATE TABLE schema_version (version INTEGER NOT NULL);
INSERT INTO schema_version (version) VALUES (0);
CREATE TABLE jobs (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  kind TEXT NOT NULL,
  device TEXT NOT NULL,
  state TEXT NOT NULL,
  request_json TEXT NOT NULL,
  error TEXT NOT NULL DEFAULT '',
  calibration_id INTEGER NOT NULL DEFAULT 0,
  created_utc TEXT NOT NULL,
  updated_utc TEXT NOT NULL);
CREATE TABLE calibrations (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  device TEXT NOT NULL,
  kind TEXT NOT NULL,
  job_id INTEGER NOT NULL,
  inputs_json TEXT NOT NULL,
  options_json TEXT NOT NULL,
  tool_version TEXT NOT NULL,
  uncertainty_json TEXT NOT NULL,
  result_json TEXT NOT NULL,
  opencv_yaml TEXT NOT NULL,
  ros_yaml TEXT NOT NULL,
  created_utc TEXT NOT NULL);
CREATE TRIGGER calibrations_never_updated BEFORE UPDATE ON calibrations
  BEGIN SELECT RAISE(ABORT, 'a calibration version is never changed'); END;
CREATE TRIGGER calibrations_never_deleted BEFORE DELETE ON calibrations
  BEGIN SELECT RAISE(ABORT, 'a calibration version is never deleted'); END;
CREATE TABLE devices (
  device TEXT PRIMARY KEY,
  current_id INTEGER NOT NULL REFERENCES calibrations(id),
  updated_utc TEXT NOT NULL);
)sql",
      // 2: a log of approvals (who was current when), and an index for history.
      R"sql(
CREATE TABLE approvals (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  device TEXT NOT NULL,
  calibration_id INTEGER NOT NULL REFERENCES calibrations(id),
  approved_utc TEXT NOT NULL);
INSERT INTO approvals (device, calibration_id, approved_utc)
  SELECT device, current_id, updated_utc FROM devices;
CREATE INDEX calibrations_by_device ON calibrations (device, id);
)sql",
      // 3: a stereo version's second ROS camera_info (the right camera's; ros_yaml holds the
      // left one's).
      R"sql(
ALTER TABLE calibrations ADD COLUMN ros_right_yaml TEXT NOT NULL DEFAULT '';
)sql",
  };
  return migrations;
}

namespace {

// One line for a failed SQLite call on `path`.
[[noreturn]] void Fail(sqlite3* db, int code, const std::string& path, const std::string& what) {
  const int primary = code & 0xff;
  const std::string detail = db ? sqlite3_errmsg(db) : sqlite3_errstr(code);
  switch (primary) {
    case SQLITE_READONLY:
      throw Error("the registry " + path + " is read-only (" + detail +
                  "): nothing was written; give --db a file the service may write");
    case SQLITE_FULL:
      throw Error("the disk holding the registry " + path + " is full: nothing was written (" + what +
                  "); free space and retry");
    case SQLITE_NOTADB:
    case SQLITE_CORRUPT:
      throw Error(path + " is not a sound SQLite database (" + detail +
                  "): give --db a new file or a flexvi registry");
    case SQLITE_CANTOPEN:
      throw Error("cannot open the registry " + path + " (" + detail +
                  "): its folder must exist and be writable");
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      throw Error("the registry " + path + " stayed locked by another process for 10 s (" + what + ")");
    case SQLITE_IOERR:
      throw Error("the registry " + path + " could not be read or written (" + detail + ", " + what + ")");
    default:
      throw Error("the registry " + path + ": " + what + " failed (" + detail + ")");
  }
}

class Statement {
 public:
  Statement(sqlite3* db, const std::string& path, const char* sql) : db_(db), path_(path) {
    const int rc = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr);
    if (rc != SQLITE_OK) Fail(db, rc, path, "preparing a query");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement& Bind(int i, const std::string& v) {
    Check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
    return *this;
  }
  Statement& Bind(int i, int64_t v) {
    Check(sqlite3_bind_int64(stmt_, i, v));
    return *this;
  }
  // True while a row is there.
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    Fail(db_, rc, path_, "a query");
  }
  std::string Text(int col) const {
    const unsigned char* t = sqlite3_column_text(stmt_, col);
    return t ? std::string(reinterpret_cast<const char*>(t), sqlite3_column_bytes(stmt_, col)) : std::string();
  }
  int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }

 private:
  void Check(int rc) {
    if (rc != SQLITE_OK) Fail(db_, rc, path_, "binding a value");
  }
  sqlite3* db_;
  const std::string& path_;
  sqlite3_stmt* stmt_ = nullptr;
};

// BEGIN IMMEDIATE ... COMMIT; rolled back when left by an exception.
class Transaction {
 public:
  Transaction(Registry* registry, sqlite3* db, const std::string& path) : db_(db), path_(path) {
    (void)registry;
    Run("BEGIN IMMEDIATE");
  }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void Commit() {
    Run("COMMIT");
    done_ = true;
  }

 private:
  void Run(const char* sql) {
    char* message = nullptr;
    const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &message);
    sqlite3_free(message);
    if (rc != SQLITE_OK) Fail(db_, rc, path_, sql);
  }
  sqlite3* db_;
  const std::string& path_;
  bool done_ = false;
};

JobRecord JobFromRow(const Statement& s) {
  JobRecord j;
  j.id = s.Int(0);
  j.kind = s.Text(1);
  j.device = s.Text(2);
  j.state = s.Text(3);
  j.request_json = s.Text(4);
  j.error = s.Text(5);
  j.calibration_id = s.Int(6);
  j.created_utc = s.Text(7);
  j.updated_utc = s.Text(8);
  return j;
}

constexpr const char* kJobColumns =
    "SELECT id, kind, device, state, request_json, error, calibration_id, created_utc, updated_utc FROM jobs ";
constexpr const char* kCalibrationColumns =
    "SELECT id, device, kind, job_id, inputs_json, options_json, tool_version, uncertainty_json, result_json, "
    "opencv_yaml, ros_yaml, created_utc, ros_right_yaml FROM calibrations ";

CalibrationRecord CalibrationFromRow(const Statement& s) {
  CalibrationRecord c;
  c.id = s.Int(0);
  c.device = s.Text(1);
  c.kind = s.Text(2);
  c.job_id = s.Int(3);
  c.inputs_json = s.Text(4);
  c.options_json = s.Text(5);
  c.tool_version = s.Text(6);
  c.uncertainty_json = s.Text(7);
  c.result_json = s.Text(8);
  c.opencv_yaml = s.Text(9);
  c.ros_yaml = s.Text(10);
  c.created_utc = s.Text(11);
  c.ros_right_yaml = s.Text(12);
  return c;
}

}  // namespace

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::vector<std::string> NearestNames(const std::string& name, const std::vector<std::string>& names,
                                      size_t max_count) {
  std::vector<std::pair<size_t, std::string>> scored;
  for (const auto& n : names) {
    const size_t d = EditDistance(name, n);
    if (2 * d <= std::max(name.size(), n.size())) scored.emplace_back(d, n);
  }
  std::sort(scored.begin(), scored.end());
  std::vector<std::string> out;
  for (const auto& [d, n] : scored) {
    if (out.size() >= max_count) break;
    if (out.empty() || out.back() != n) out.push_back(n);
  }
  return out;
}

std::string UtcNow() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[40];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof(out), "%s.%03dZ", buf, static_cast<int>(ms));
  return out;
}

Registry::Registry(const std::string& path) : path_(path) {
  Require(!path.empty(), "the registry needs a file name (--db)");
  const int rc = sqlite3_open_v2(path.c_str(), &db_,
                                 SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3* db = db_;
    db_ = nullptr;
    try {
      Fail(db, rc, path_, "opening");
    } catch (...) {
      sqlite3_close(db);
      throw;
    }
  }
  try {
    if (sqlite3_db_readonly(db_, "main") == 1)
      throw Error("the registry " + path_ +
                  " is read-only (file or folder permissions): give --db a file the service may write");
    sqlite3_busy_timeout(db_, 10000);
    sqlite3_extended_result_codes(db_, 1);
    {
      Statement s(db_, path_, "PRAGMA journal_mode=WAL");
      const std::string mode = s.Step() ? s.Text(0) : "";
      Require(mode == "wal", "the registry " + path_ + " cannot use write-ahead logging (journal mode " + mode +
                                 "): put it on a local file system");
    }
    // FULL: a committed version survives a power cut, not only a killed process.
    Exec("PRAGMA synchronous=FULL");
    Exec("PRAGMA foreign_keys=ON");
    Migrate();
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

Registry::~Registry() {
  if (db_) sqlite3_close(db_);
}

void Registry::Exec(const std::string& sql) {
  char* message = nullptr;
  const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &message);
  sqlite3_free(message);
  if (rc != SQLITE_OK) Fail(db_, rc, path_, "updating the schema");
}

void Registry::Migrate() {
  std::lock_guard<std::mutex> lock(mutex_);
  Transaction tx(this, db_, path_);
  int version = 0;
  bool has_version_table = false;
  int tables = 0;
  {
    Statement s(db_, path_, "SELECT name FROM sqlite_master WHERE type = 'table'");
    while (s.Step()) {
      ++tables;
      if (s.Text(0) == "schema_version") has_version_table = true;
    }
  }
  if (has_version_table) {
    Statement s(db_, path_, "SELECT version FROM schema_version");
    Require(s.Step(), path_ + " has an empty schema_version table: it is not a flexvi registry");
    version = static_cast<int>(s.Int(0));
  } else {
    Require(tables == 0, path_ + " is a SQLite database but not a flexvi registry (it has tables and no "
                                 "schema_version): give --db a new file");
  }
  const int latest = static_cast<int>(RegistryMigrations().size());
  Require(version <= latest, "the registry " + path_ + " has schema version " + std::to_string(version) +
                                 ", newer than this flexvi knows (" + std::to_string(latest) +
                                 "): use a newer flexvi");
  for (int v = version + 1; v <= latest; ++v) {
    Exec(RegistryMigrations()[v - 1]);
    Exec("UPDATE schema_version SET version = " + std::to_string(v));
  }
  tx.Commit();
}

void Registry::SetQueryOnly(bool query_only) {
  std::lock_guard<std::mutex> lock(mutex_);
  Exec(query_only ? "PRAGMA query_only=1" : "PRAGMA query_only=0");
}

int Registry::SchemaVersion() {
  std::lock_guard<std::mutex> lock(mutex_);
  Statement s(db_, path_, "SELECT version FROM schema_version");
  return s.Step() ? static_cast<int>(s.Int(0)) : 0;
}

std::string Registry::JournalMode() {
  std::lock_guard<std::mutex> lock(mutex_);
  Statement s(db_, path_, "PRAGMA journal_mode");
  return s.Step() ? s.Text(0) : "";
}

std::string Registry::IntegrityCheck() {
  std::lock_guard<std::mutex> lock(mutex_);
  Statement s(db_, path_, "PRAGMA integrity_check");
  std::string out;
  while (s.Step()) out += (out.empty() ? "" : "\n") + s.Text(0);
  return out;
}

int64_t Registry::AddJob(const std::string& kind, const std::string& device, const std::string& request_json) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string now = UtcNow();
  Statement s(db_, path_,
              "INSERT INTO jobs (kind, device, state, request_json, created_utc, updated_utc) "
              "VALUES (?, ?, ?, ?, ?, ?)");
  s.Bind(1, kind).Bind(2, device).Bind(3, std::string(kJobQueued)).Bind(4, request_json).Bind(5, now).Bind(6, now);
  s.Step();
  return sqlite3_last_insert_rowid(db_);
}

void Registry::SetJobState(int64_t job_id, const std::string& state, const std::string& error) {
  std::lock_guard<std::mutex> lock(mutex_);
  Statement s(db_, path_, "UPDATE jobs SET state = ?, error = ?, updated_utc = ? WHERE id = ?");
  s.Bind(1, state).Bind(2, error).Bind(3, UtcNow()).Bind(4, job_id);
  s.Step();
  Require(sqlite3_changes(db_) == 1, "no job " + std::to_string(job_id) + " in the registry");
}

std::optional<JobRecord> Registry::Job(int64_t job_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  Statement s(db_, path_, (std::string(kJobColumns) + "WHERE id = ?").c_str());
  s.Bind(1, job_id);
  if (!s.Step()) return std::nullopt;
  return JobFromRow(s);
}

std::vector<JobRecord> Registry::Jobs(const JobQuery& q, bool* more) {
  Require(q.limit >= 1, "a job listing needs a limit of at least 1");
  std::lock_guard<std::mutex> lock(mutex_);
  // Unset filters match everything, so that one statement serves every combination.
  Statement s(db_, path_,
              (std::string(kJobColumns) +
               "WHERE (?1 = '' OR device = ?1) AND (?2 = '' OR state = ?2) AND (?3 <= 0 OR id < ?3) "
               "ORDER BY id DESC LIMIT ?4").c_str());
  s.Bind(1, q.device).Bind(2, q.state).Bind(3, q.before_id).Bind(4, static_cast<int64_t>(q.limit) + 1);
  std::vector<JobRecord> out;
  while (s.Step()) out.push_back(JobFromRow(s));
  const bool left_out = out.size() > static_cast<size_t>(q.limit);
  if (left_out) out.pop_back();
  if (more) *more = left_out;
  return out;
}

int Registry::MarkUnfinishedInterrupted() {
  std::lock_guard<std::mutex> lock(mutex_);
  Statement s(db_, path_,
              "UPDATE jobs SET state = ?, error = ?, updated_utc = ? WHERE state IN (?, ?)");
  s.Bind(1, std::string(kJobInterrupted))
      .Bind(2, std::string("the service stopped before the job finished; submit it again"))
      .Bind(3, UtcNow())
      .Bind(4, std::string(kJobQueued))
      .Bind(5, std::string(kJobRunning));
  s.Step();
  return sqlite3_changes(db_);
}

int64_t Registry::AddCalibration(CalibrationRecord r, bool make_current) {
  Require(!r.device.empty(), "a calibration needs a device name");
  std::lock_guard<std::mutex> lock(mutex_);
  Transaction tx(this, db_, path_);
  r.created_utc = UtcNow();
  {
    Statement s(db_, path_,
                "INSERT INTO calibrations (device, kind, job_id, inputs_json, options_json, tool_version, "
                "uncertainty_json, result_json, opencv_yaml, ros_yaml, created_utc, ros_right_yaml) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    s.Bind(1, r.device).Bind(2, r.kind).Bind(3, r.job_id).Bind(4, r.inputs_json).Bind(5, r.options_json);
    s.Bind(6, r.tool_version).Bind(7, r.uncertainty_json).Bind(8, r.result_json).Bind(9, r.opencv_yaml);
    s.Bind(10, r.ros_yaml).Bind(11, r.created_utc).Bind(12, r.ros_right_yaml);
    s.Step();
  }
  const int64_t id = sqlite3_last_insert_rowid(db_);
  if (r.job_id != 0) {
    Statement s(db_, path_, "UPDATE jobs SET state = ?, calibration_id = ?, error = '', updated_utc = ? WHERE id = ?");
    s.Bind(1, std::string(kJobDone)).Bind(2, id).Bind(3, r.created_utc).Bind(4, r.job_id);
    s.Step();
    Require(sqlite3_changes(db_) == 1, "no job " + std::to_string(r.job_id) + " in the registry");
  }
  if (make_current) {
    Statement s(db_, path_,
                "INSERT INTO devices (device, current_id, updated_utc) VALUES (?, ?, ?) "
                "ON CONFLICT(device) DO UPDATE SET current_id = excluded.current_id, updated_utc = excluded.updated_utc");
    s.Bind(1, r.device).Bind(2, id).Bind(3, r.created_utc);
    s.Step();
    Statement log(db_, path_, "INSERT INTO approvals (device, calibration_id, approved_utc) VALUES (?, ?, ?)");
    log.Bind(1, r.device).Bind(2, id).Bind(3, r.created_utc);
    log.Step();
  }
  tx.Commit();
  return id;
}

std::optional<CalibrationRecord> Registry::Calibration(int64_t id) {
  std::lock_guard<std::mutex> lock(mutex_);
  Statement s(db_, path_, (std::string(kCalibrationColumns) + "WHERE id = ?").c_str());
  s.Bind(1, id);
  if (!s.Step()) return std::nullopt;
  return CalibrationFromRow(s);
}

std::optional<CalibrationRecord> Registry::Current(const std::string& device) {
  std::lock_guard<std::mutex> lock(mutex_);
  Statement s(db_, path_,
              (std::string(kCalibrationColumns) +
               "WHERE id = (SELECT current_id FROM devices WHERE device = ?)").c_str());
  s.Bind(1, device);
  if (!s.Step()) return std::nullopt;
  return CalibrationFromRow(s);
}

std::vector<CalibrationRecord> Registry::History(const std::string& device) {
  std::lock_guard<std::mutex> lock(mutex_);
  Statement s(db_, path_, (std::string(kCalibrationColumns) + "WHERE device = ? ORDER BY id").c_str());
  s.Bind(1, device);
  std::vector<CalibrationRecord> out;
  while (s.Step()) out.push_back(CalibrationFromRow(s));
  return out;
}

std::vector<DeviceRecord> Registry::Devices() {
  std::lock_guard<std::mutex> lock(mutex_);
  Statement s(db_, path_,
              "SELECT d.device, "
              "COALESCE((SELECT kind FROM calibrations c WHERE c.device = d.device ORDER BY id DESC LIMIT 1), "
              "         (SELECT kind FROM jobs j WHERE j.device = d.device ORDER BY id DESC LIMIT 1), ''), "
              "COALESCE((SELECT current_id FROM devices p WHERE p.device = d.device), 0), "
              "(SELECT COUNT(*) FROM calibrations c WHERE c.device = d.device), "
              "COALESCE((SELECT MAX(id) FROM calibrations c WHERE c.device = d.device), 0), "
              "(SELECT COUNT(*) FROM jobs j WHERE j.device = d.device) "
              "FROM (SELECT device FROM calibrations UNION SELECT device FROM jobs) d ORDER BY d.device");
  std::vector<DeviceRecord> out;
  while (s.Step()) {
    DeviceRecord d;
    d.device = s.Text(0);
    d.kind = s.Text(1);
    d.current_id = s.Int(2);
    d.calibrations = s.Int(3);
    d.latest_id = s.Int(4);
    d.jobs = s.Int(5);
    out.push_back(d);
  }
  return out;
}

bool Registry::HasDevice(const std::string& device) {
  std::lock_guard<std::mutex> lock(mutex_);
  Statement s(db_, path_,
              "SELECT EXISTS (SELECT 1 FROM calibrations WHERE device = ?1) OR "
              "EXISTS (SELECT 1 FROM jobs WHERE device = ?1)");
  s.Bind(1, device);
  return s.Step() && s.Int(0) != 0;
}

void Registry::Approve(const std::string& device, int64_t calibration_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  Transaction tx(this, db_, path_);
  {
    Statement s(db_, path_, "SELECT device FROM calibrations WHERE id = ?");
    s.Bind(1, calibration_id);
    Require(s.Step(), "no calibration version " + std::to_string(calibration_id) + " in the registry");
    const std::string owner = s.Text(0);
    Require(owner == device, "calibration version " + std::to_string(calibration_id) + " is of device '" + owner +
                                 "', not '" + device + "'");
  }
  const std::string now = UtcNow();
  Statement s(db_, path_,
              "INSERT INTO devices (device, current_id, updated_utc) VALUES (?, ?, ?) "
              "ON CONFLICT(device) DO UPDATE SET current_id = excluded.current_id, updated_utc = excluded.updated_utc");
  s.Bind(1, device).Bind(2, calibration_id).Bind(3, now);
  s.Step();
  Statement log(db_, path_, "INSERT INTO approvals (device, calibration_id, approved_utc) VALUES (?, ?, ?)");
  log.Bind(1, device).Bind(2, calibration_id).Bind(3, now);
  log.Step();
  tx.Commit();
}

}  // namespace flexvi
