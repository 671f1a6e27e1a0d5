#include "flexvi/service/registry.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "flexvi/core/error.h"

namespace fs = std::filesystem;

namespace flexvi {
namespace {

class RegistryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("flexvi_registry_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

CalibrationRecord Version(const std::string& device, int i) {
  CalibrationRecord r;
  r.device = device;
  r.kind = "camera";
  r.inputs_json = R"([{"path":"/a.png","fnv1a64":"00ff","bytes":3}])";
  r.options_json = "{}";
  r.tool_version = "flexvi test";
  r.uncertainty_json = "{}";
  r.result_json = nlohmann::json{{"i", i}, {"pad", std::string(20000, 'x')}}.dump();
  return r;
}

// SQL straight on the file, beside the Registry: the SQLite result code.
int RawExec(const std::string& path, const std::string& sql, std::string* message = nullptr) {
  sqlite3* db = nullptr;
  sqlite3_open(path.c_str(), &db);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  if (message) *message = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(db);
  return rc;
}

TEST_F(RegistryTest, NewFileHasTheSchemaInWalMode) {
  Registry r(P("cell.sqlite"));
  EXPECT_EQ(r.SchemaVersion(), Registry::kSchemaVersion);
  EXPECT_EQ(r.SchemaVersion(), static_cast<int>(RegistryMigrations().size()));
  EXPECT_EQ(r.JournalMode(), "wal");
  EXPECT_EQ(r.IntegrityCheck(), "ok");
}

TEST_F(RegistryTest, VersionsAreNeverOverwrittenNorDeleted) {
  const std::string path = P("cell.sqlite");
  int64_t a = 0, b = 0;
  {
    Registry r(path);
    a = r.AddCalibration(Version("cam1", 1), false);
    b = r.AddCalibration(Version("cam1", 2), false);
    r.AddCalibration(Version("cam2", 3), false);
  }
  EXPECT_NE(a, b);
  std::string message;
  EXPECT_NE(RawExec(path, "UPDATE calibrations SET result_json = '{}' WHERE id = " + std::to_string(a), &message),
            SQLITE_OK);
  EXPECT_NE(message.find("never changed"), std::string::npos) << message;
  EXPECT_NE(RawExec(path, "DELETE FROM calibrations", &message), SQLITE_OK);
  EXPECT_NE(message.find("never deleted"), std::string::npos) << message;
  Registry r(path);
  const auto history = r.History("cam1");
  ASSERT_EQ(history.size(), 2u);
  EXPECT_EQ(history[0].id, a);
  EXPECT_EQ(history[1].id, b);
  EXPECT_EQ(nlohmann::json::parse(history[0].result_json)["i"], 1);
  EXPECT_EQ(nlohmann::json::parse(history[1].result_json)["i"], 2);
  EXPECT_EQ(history[0].tool_version, "flexvi test");
  EXPECT_EQ(history[0].inputs_json, Version("cam1", 1).inputs_json);
  EXPECT_FALSE(history[0].created_utc.empty());
  EXPECT_EQ(r.History("cam2").size(), 1u);
  EXPECT_TRUE(r.History("cam3").empty());
}

TEST_F(RegistryTest, ApproveMovesTheCurrentPointer) {
  Registry r(P("cell.sqlite"));
  const int64_t a = r.AddCalibration(Version("cam1", 1), false);
  EXPECT_FALSE(r.Current("cam1").has_value());  // not approved
  r.Approve("cam1", a);
  ASSERT_TRUE(r.Current("cam1").has_value());
  EXPECT_EQ(r.Current("cam1")->id, a);
  const int64_t b = r.AddCalibration(Version("cam1", 2), true);  // approved on arrival
  EXPECT_EQ(r.Current("cam1")->id, b);
  r.Approve("cam1", a);  // back to the older version
  EXPECT_EQ(r.Current("cam1")->id, a);
  const int64_t c = r.AddCalibration(Version("cam2", 3), false);
  EXPECT_THROW(r.Approve("cam1", c), Error);       // another device's version
  EXPECT_THROW(r.Approve("cam1", 999), Error);     // no such version
  EXPECT_EQ(r.Current("cam1")->id, a);
  EXPECT_FALSE(r.Current("cam2").has_value());
  try {
    r.Approve("cam1", c);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("of device 'cam2'"), std::string::npos) << e.what();
  }
}

TEST_F(RegistryTest, DevicesAndJobsListWhatTheRegistryHolds) {
  Registry r(P("cell.sqlite"));
  EXPECT_TRUE(r.Devices().empty());
  EXPECT_FALSE(r.HasDevice("cam1"));
  // cam1: two versions, the first approved; arm: a hand-eye job that failed, no version.
  const int64_t j1 = r.AddJob("camera", "cam1", "{}");
  CalibrationRecord v = Version("cam1", 1);
  v.job_id = j1;
  const int64_t c1 = r.AddCalibration(v, true);
  const int64_t j2 = r.AddJob("handeye", "arm", "{}");
  r.SetJobState(j2, kJobFailed, "no poses");
  const int64_t c2 = r.AddCalibration(Version("cam1", 2), false);
  const int64_t j3 = r.AddJob("camera", "cam1", "{}");

  const std::vector<DeviceRecord> d = r.Devices();
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].device, "arm");  // by name
  EXPECT_EQ(d[0].kind, "handeye");
  EXPECT_EQ(d[0].current_id, 0);
  EXPECT_EQ(d[0].calibrations, 0);
  EXPECT_EQ(d[0].latest_id, 0);
  EXPECT_EQ(d[0].jobs, 1);
  EXPECT_EQ(d[1].device, "cam1");
  EXPECT_EQ(d[1].kind, "camera");
  EXPECT_EQ(d[1].current_id, c1);
  EXPECT_EQ(d[1].calibrations, 2);
  EXPECT_EQ(d[1].latest_id, c2);
  EXPECT_EQ(d[1].jobs, 2);
  EXPECT_TRUE(r.HasDevice("arm"));
  EXPECT_TRUE(r.HasDevice("cam1"));
  EXPECT_FALSE(r.HasDevice("cam"));

  const auto ids = [](const std::vector<JobRecord>& jobs) {
    std::vector<int64_t> out;
    for (const auto& j : jobs) out.push_back(j.id);
    return out;
  };
  bool more = true;
  EXPECT_EQ(ids(r.Jobs({}, &more)), (std::vector<int64_t>{j3, j2, j1}));  // newest first
  EXPECT_FALSE(more);
  JobQuery q;
  q.device = "cam1";
  EXPECT_EQ(ids(r.Jobs(q)), (std::vector<int64_t>{j3, j1}));
  q.state = kJobDone;
  const auto done = r.Jobs(q);
  ASSERT_EQ(ids(done), (std::vector<int64_t>{j1}));
  EXPECT_EQ(done[0].calibration_id, c1);
  q = {};
  q.state = kJobFailed;
  const auto failed = r.Jobs(q);
  ASSERT_EQ(ids(failed), (std::vector<int64_t>{j2}));
  EXPECT_EQ(failed[0].error, "no poses");
  // Bounded: the limit, and the next page from the last id.
  q = {};
  q.limit = 2;
  EXPECT_EQ(ids(r.Jobs(q, &more)), (std::vector<int64_t>{j3, j2}));
  EXPECT_TRUE(more);
  q.before_id = j2;
  EXPECT_EQ(ids(r.Jobs(q, &more)), (std::vector<int64_t>{j1}));
  EXPECT_FALSE(more);
  q.limit = 0;
  EXPECT_THROW(r.Jobs(q), Error);
}

TEST(NearestNamesTest, EditDistanceAndTheNearestNames) {
  EXPECT_EQ(EditDistance("", ""), 0u);
  EXPECT_EQ(EditDistance("abc", ""), 3u);
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);  // the textbook case
  EXPECT_EQ(EditDistance("cell1/cam1", "cell1/cma1"), 2u);  // a swap: two substitutions
  EXPECT_EQ(EditDistance("bootstrap", "bootstrap_samples"), 8u);
  const std::vector<std::string> devices = {"cell1/cam1", "cell1/cam2", "cell2/cam1", "cell1/arm", "lab/rig"};
  EXPECT_EQ(NearestNames("cell1/cma1", devices), (std::vector<std::string>{"cell1/cam1", "cell1/cam2", "cell2/cam1"}));
  EXPECT_EQ(NearestNames("cell1/cam2", devices, 1), (std::vector<std::string>{"cell1/cam2"}));
  EXPECT_EQ(NearestNames("lab/rigg", devices, 1), (std::vector<std::string>{"lab/rig"}));
  EXPECT_TRUE(NearestNames("something else entirely", devices).empty());  // no hint beats a wrong one
  EXPECT_TRUE(NearestNames("x", {}).empty());
}

TEST_F(RegistryTest, UnfinishedJobsBecomeInterruptedFinishedOnesStay) {
  const std::string path = P("cell.sqlite");
  int64_t running = 0, queued = 0, done = 0, failed = 0, version = 0;
  {
    Registry r(path);
    running = r.AddJob("camera", "cam1", "{}");
    r.SetJobState(running, kJobRunning);
    queued = r.AddJob("camera", "cam1", "{}");
    done = r.AddJob("camera", "cam1", "{\"x\":1}");
    CalibrationRecord rec = Version("cam1", 1);
    rec.job_id = done;
    version = r.AddCalibration(rec, true);
    failed = r.AddJob("camera", "cam1", "{}");
    r.SetJobState(failed, kJobFailed, "the pattern was found in none of the 3 images");
    EXPECT_EQ(r.Job(running)->state, kJobRunning);
    EXPECT_EQ(r.Job(done)->state, kJobDone);
    EXPECT_EQ(r.Job(done)->calibration_id, version);
    EXPECT_THROW(r.SetJobState(12345, kJobDone), Error);
  }
  Registry r(path);  // a new process would do this at start-up
  EXPECT_EQ(r.MarkUnfinishedInterrupted(), 2);
  EXPECT_EQ(r.Job(running)->state, kJobInterrupted);
  EXPECT_EQ(r.Job(queued)->state, kJobInterrupted);
  EXPECT_FALSE(r.Job(running)->error.empty());
  EXPECT_EQ(r.Job(done)->state, kJobDone);
  EXPECT_EQ(r.Job(done)->request_json, "{\"x\":1}");
  EXPECT_EQ(r.Job(failed)->state, kJobFailed);
  EXPECT_EQ(r.Job(failed)->error, "the pattern was found in none of the 3 images");
  EXPECT_EQ(r.Current("cam1")->id, version);
  EXPECT_FALSE(r.Job(999).has_value());
  EXPECT_EQ(r.MarkUnfinishedInterrupted(), 0);
}

TEST_F(RegistryTest, MigratesAVersionOneFileKeepingItsData) {
  const std::string path = P("old.sqlite");
  ASSERT_EQ(RawExec(path, RegistryMigrations()[0] + "UPDATE schema_version SET version = 1;"
                          "INSERT INTO calibrations (device, kind, job_id, inputs_json, options_json, tool_version,"
                          " uncertainty_json, result_json, opencv_yaml, ros_yaml, created_utc) VALUES"
                          " ('cam1', 'camera', 0, '[]', '{}', 'flexvi 0.0', '{}', '{\"i\":7}', '', '', 't0');"
                          "INSERT INTO devices (device, current_id, updated_utc) VALUES ('cam1', 1, 't1');"),
            SQLITE_OK);
  Registry r(path);
  EXPECT_EQ(r.SchemaVersion(), 3);
  ASSERT_TRUE(r.Current("cam1").has_value());
  EXPECT_EQ(r.Current("cam1")->result_json, "{\"i\":7}");
  EXPECT_EQ(r.Current("cam1")->ros_right_yaml, "");  // migration 3's column, empty for the old version
  EXPECT_EQ(r.Current("cam1")->tool_version, "flexvi 0.0");
  // Migration 2's approvals log starts with the pointer that was there.
  sqlite3* db = nullptr;
  sqlite3_open(path.c_str(), &db);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, "SELECT device, calibration_id, approved_utc FROM approvals", -1, &s, nullptr);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)), "cam1");
  EXPECT_EQ(sqlite3_column_int(s, 1), 1);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(s, 2)), "t1");
  EXPECT_EQ(sqlite3_step(s), SQLITE_DONE);
  sqlite3_finalize(s);
  sqlite3_close(db);
  EXPECT_EQ(r.IntegrityCheck(), "ok");
}

TEST_F(RegistryTest, RefusesNewerSchemasOtherDatabasesAndNonDatabases) {
  const std::string newer = P("newer.sqlite");
  { Registry r(newer); }
  ASSERT_EQ(RawExec(newer, "UPDATE schema_version SET version = 99"), SQLITE_OK);
  try {
    Registry r(newer);
    ADD_FAILURE() << "opened a newer schema";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("schema version 99, newer than this flexvi knows (3)"), std::string::npos)
        << e.what();
  }
  const std::string other = P("other.sqlite");
  ASSERT_EQ(RawExec(other, "CREATE TABLE t (x)"), SQLITE_OK);
  try {
    Registry r(other);
    ADD_FAILURE() << "opened another program's database";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a flexvi registry"), std::string::npos) << e.what();
  }
  const std::string text = P("notes.txt");
  std::ofstream(text) << std::string(5000, 'n');
  try {
    Registry r(text);
    ADD_FAILURE() << "opened a text file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is not a sound SQLite database"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Registry(P("no/such/folder/cell.sqlite")), Error);
}

// A registry the process may not write (as root, a child drops to user nobody, for whom
// file permissions hold): one clear flexvi::Error, no crash.
TEST_F(RegistryTest, ReadOnlyFileGivesAClearError) {
  const std::string path = P("cell.sqlite");
  {
    Registry r(path);
    r.AddCalibration(Version("cam1", 1), true);
  }
  fs::permissions(dir_, fs::perms::all);
  fs::permissions(path, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  int pipe_fds[2];
  ASSERT_EQ(pipe(pipe_fds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(pipe_fds[0]);
    if (geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) _exit(3);
    std::string message = "opened";
    try {
      Registry r(path);
      r.AddJob("camera", "cam1", "{}");
    } catch (const Error& e) {
      message = e.what();
    } catch (...) {
      message = "another exception";
    }
    if (write(pipe_fds[1], message.data(), message.size()) < 0) _exit(4);
    _exit(0);
  }
  close(pipe_fds[1]);
  std::string message;
  char buf[512];
  for (ssize_t n; (n = read(pipe_fds[0], buf, sizeof(buf))) > 0;) message.append(buf, n);
  close(pipe_fds[0]);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);
  EXPECT_NE(message.find("the registry " + path + " is read-only"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write);
  Registry r(path);  // untouched
  EXPECT_EQ(r.History("cam1").size(), 1u);
  EXPECT_EQ(r.IntegrityCheck(), "ok");
}

// A writer killed by SIGKILL in the middle of its stream of versions: every version it
// committed is there whole, the current pointer is the last one's, and integrity_check
// passes.
TEST_F(RegistryTest, SurvivesAWriterKilledMidStream) {
  const std::string path = P("cell.sqlite");
  { Registry r(path); }
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      Registry r(path);
      for (int i = 0; i < 1000000; ++i) {
        const int64_t job = r.AddJob("camera", "cam1", "{}");
        r.SetJobState(job, kJobRunning);
        CalibrationRecord rec = Version("cam1", i);
        rec.job_id = job;
        r.AddCalibration(rec, true);
      }
    } catch (...) {
      _exit(1);
    }
    _exit(0);
  }
  Registry reader(path);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (reader.History("cam1").size() < 40 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(kill(child, SIGKILL), 0);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the writer ended before it was killed";
  Registry r(path);
  EXPECT_EQ(r.IntegrityCheck(), "ok");
  const auto history = r.History("cam1");
  ASSERT_GE(history.size(), 40u);
  for (size_t i = 0; i < history.size(); ++i) {
    const auto j = nlohmann::json::parse(history[i].result_json);
    EXPECT_EQ(j["i"], static_cast<int>(i));
    EXPECT_EQ(j["pad"].get<std::string>().size(), 20000u);
    EXPECT_EQ(r.Job(history[i].job_id)->state, kJobDone);
  }
  EXPECT_EQ(r.Current("cam1")->id, history.back().id);
  // The job the writer was in the middle of, if any, is reported interrupted.
  EXPECT_LE(r.MarkUnfinishedInterrupted(), 1);
  EXPECT_EQ(r.IntegrityCheck(), "ok");
}

}  // namespace
}  // namespace flexvi
