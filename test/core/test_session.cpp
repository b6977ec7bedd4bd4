// The mapping session (core/session.h), ROS-free: what the node and topo_slam_offline do with the
// map database. A restarted session continues its map with frame indices after it, a killed one
// loses nothing it committed, a full or bounded disk stops nothing and the first write that works
// again stores everything missed, read-only and localisation never write, and labels, resets,
// loads and saves keep the database and the map in memory together.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "../support/raw_sql.h"
#include "../support/scene_frames.h"
#include "../support/temp_folder.h"
#include "omni_topo_slam/core/log.h"
#include "omni_topo_slam/core/session.h"
#include "omni_topo_slam/core/storage/map_store.h"

extern char** environ;

namespace omni_topo_slam
{
namespace
{
namespace fs = std::filesystem;
using namespace test_support;

/// Three scenes, then revisits of the first two and a dark frame: new places and loop closures.
const std::vector<Step> kSteps = { { 0, 0 },  { 0, 5 }, { 0, 10 }, { 1, 0 },  { 1, 6 }, { 1, 12 },
                                   { 2, 0 },  { 2, 5 }, { 2, 11 }, { 0, -4 }, { 0, 7 }, { kDark, 0 },
                                   { 1, -5 }, { 1, 9 }, { 3, 0 },  { 3, 6 } };
/// The environment variables of the helper that is killed mid-run (KilledHelper below).
constexpr const char* kKillDbVariable = "OMNI_TOPO_SESSION_KILL_DB";
constexpr const char* kKillFramesVariable = "OMNI_TOPO_SESSION_KILL_FRAMES";

SessionOptions onDatabase(const std::string& path)
{
  SessionOptions options;
  options.database = path;
  return options;
}

/// A small JPEG-like picture of a frame (any bytes do: the session only keeps them).
std::vector<unsigned char> pictureOf(FrameIndex frame)
{
  return { 0xFF, 0xD8, static_cast<unsigned char>(frame & 0xFF), 0xFF, 0xD9 };
}

/// Processes kSteps[first, last) as frames numbered from session.nextFrameIndex().
std::vector<SessionFrame> run(MapSession& session, std::size_t first, std::size_t last)
{
  std::vector<SessionFrame> out;
  for (std::size_t i = first; i < last; ++i)
  {
    const FrameIndex frame = session.nextFrameIndex();
    out.push_back(session.process(frameInput(kSteps[i], frame), pictureOf(frame)));
    EXPECT_TRUE(out.back().result.accepted) << out.back().result.error;
  }
  return out;
}

/// The frames of a stored map, in processing order, with their places.
std::vector<std::pair<FrameIndex, PlaceId>> framesOf(const MapSnapshot& map)
{
  std::vector<std::pair<FrameIndex, PlaceId>> out;
  for (const FrameRecord& f : map.frames)
    out.emplace_back(f.frame, f.node);
  return out;
}

MapSnapshot storedMap(const std::string& path)
{
  Pipeline p(testParams());
  loadMapFile(path, true, p);
  return p.snapshot();
}
}  // namespace

TEST(MapSession, ARestartedSessionContinuesTheMapWithFrameIndicesAfterIt)
{
  TempFolder folder;
  const std::string db = folder / "map.db";
  std::vector<std::pair<FrameIndex, PlaceId>> first_run;
  {
    MapSession session(testParams(), onDatabase(db));
    EXPECT_FALSE(session.continued());
    EXPECT_EQ(session.nextFrameIndex(), 0);
    run(session, 0, 9);
    first_run = framesOf(session.pipeline().snapshot());
  }
  EXPECT_EQ(framesOf(storedMap(db)), first_run);

  SessionOptions options = onDatabase(db);
  options.session_stamp = 5000.25;
  {
    MapSession session(testParams(), options);
    EXPECT_TRUE(session.continued());
    EXPECT_EQ(session.source(), db);
    EXPECT_EQ(session.map().numFrames(), 9u);
    EXPECT_EQ(session.map().session(), 1);              // a new session ...
    EXPECT_EQ(session.map().currentPlace(), kNoPlace);  // ... with no edge from the last place
    EXPECT_EQ(session.nextFrameIndex(), 9);
    const auto frames = run(session, 9, kSteps.size());
    EXPECT_EQ(frames.front().result.record.frame, 9);
    EXPECT_GT(session.map().numPlaces(), 0u);
  }
  const MapSnapshot stored = storedMap(db);
  ASSERT_EQ(stored.frames.size(), kSteps.size());
  for (std::size_t i = 0; i < first_run.size(); ++i)
    EXPECT_EQ(framesOf(stored)[i], first_run[i]) << "frame " << i;  // the first session's frames keep their places
  // The second session's revisits of scenes 0 and 1 close loops with the first session: each
  // joins a place that holds a first-session frame of its scene.
  for (std::size_t i = first_run.size(); i < kSteps.size(); ++i)
  {
    const int scene = kSteps[i].scene;
    if (scene != 0 && scene != 1)
      continue;
    std::set<PlaceId> places_of_scene;
    for (std::size_t j = 0; j < first_run.size(); ++j)
      if (kSteps[j].scene == scene)
        places_of_scene.insert(first_run[j].second);
    EXPECT_EQ(places_of_scene.count(stored.frames[i].node), 1u)
        << "frame " << i << " (scene " << scene << ") is in place " << stored.frames[i].node;
  }
  // The session start is written once, with its stamp (session 0: the stamp of its first frame).
  EXPECT_EQ(test_support::rawSql(db, "SELECT id, started_stamp FROM sessions ORDER BY id"),
            (std::vector<std::vector<std::string>>{ { "0", "100.0" }, { "1", "5000.25" } }));
}

TEST(MapSession, EverySessionRecordsItsRobotAndOldDatabasesWithoutRobotsStillLoad)
{
  TempFolder folder;
  const std::string db = folder / "robot_a.db";
  {
    MapSession session(testParams(), onDatabase(db));  // no name given: the file's stem
    EXPECT_EQ(session.robot(), "robot_a");
    run(session, 0, 5);
  }
  SessionOptions options = onDatabase(db);
  options.robot = "rover 2";
  {
    MapSession session(testParams(), options);
    EXPECT_EQ(session.robot(), "rover 2");
    run(session, 5, 9);
  }
  {
    const StoredMap stored = MapStore(db, true, testParams().matching).load();
    ASSERT_EQ(stored.sessions.size(), 2u);
    EXPECT_EQ(stored.sessions[0].robot, "robot_a");
    EXPECT_EQ(stored.sessions[1].robot, "rover 2");
  }

  // A database written before robots were recorded has no robot column: it loads (read-only,
  // nothing written), knows no robot, and a writer adds the column without losing anything.
  test_support::rawSql(db, "ALTER TABLE sessions DROP COLUMN robot", SQLITE_OPEN_READWRITE);
  const MapSnapshot before = storedMap(db);
  {
    const StoredMap stored = MapStore(db, true, testParams().matching).load();
    ASSERT_EQ(stored.sessions.size(), 2u);
    EXPECT_EQ(stored.sessions[0].robot, "");
    EXPECT_TRUE(test_support::rawSql(db, "SELECT 1 FROM pragma_table_info('sessions') WHERE name = 'robot'").empty());
  }
  options.robot = "rover 3";
  {
    MapSession session(testParams(), options);
    EXPECT_EQ(session.map().numFrames(), 9u);
    run(session, 9, 12);
  }
  const StoredMap stored = MapStore(db, true, testParams().matching).load();
  ASSERT_EQ(stored.sessions.size(), 3u);
  EXPECT_EQ(stored.sessions[0].robot, "");
  EXPECT_EQ(stored.sessions[2].robot, "rover 3");
  ASSERT_EQ(stored.snapshot.frames.size(), 12u);
  for (std::size_t i = 0; i < before.frames.size(); ++i)
    EXPECT_EQ(stored.snapshot.frames[i].node, before.frames[i].node) << "frame " << i;
}

// The helper of the kill test, run in a process of its own: processes the frames and dies by
// SIGKILL without closing anything (a process killed by the OOM killer or kill -9).
TEST(MapSession, DISABLED_KilledHelper)
{
  const char* db = std::getenv(kKillDbVariable);
  const char* frames = std::getenv(kKillFramesVariable);
  ASSERT_TRUE(db && frames);
  auto* session = new MapSession(testParams(), onDatabase(db));  // never destroyed
  run(*session, 0, static_cast<std::size_t>(std::atoi(frames)));
  std::raise(SIGKILL);
}

TEST(MapSession, AKilledSessionLosesNothingItCommitted)
{
  TempFolder folder;
  const std::string db = folder / "killed.db";
  constexpr std::size_t kFrames = 11;
  ::setenv(kKillDbVariable, db.c_str(), 1);
  ::setenv(kKillFramesVariable, std::to_string(kFrames).c_str(), 1);
  std::string self = fs::read_symlink("/proc/self/exe").string();
  std::string filter = "--gtest_filter=MapSession.DISABLED_KilledHelper";
  std::string disabled = "--gtest_also_run_disabled_tests";
  char* argv[] = { self.data(), filter.data(), disabled.data(), nullptr };
  pid_t child = 0;
  ASSERT_EQ(::posix_spawn(&child, self.c_str(), nullptr, nullptr, argv, environ), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ::unsetenv(kKillDbVariable);
  ::unsetenv(kKillFramesVariable);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "status " << status;
  EXPECT_TRUE(fs::exists(db + "-wal"));  // killed: the log was never folded back

  // Every frame committed before the kill is there, in the places an uninterrupted run gives.
  MapSession memory(testParams(), SessionOptions{});
  run(memory, 0, kFrames);
  MapSession restarted(testParams(), onDatabase(db));
  EXPECT_EQ(framesOf(restarted.pipeline().snapshot()), framesOf(memory.pipeline().snapshot()));
  EXPECT_EQ(restarted.nextFrameIndex(), static_cast<FrameIndex>(kFrames));
}

TEST(MapSession, ABoundedDatabaseKeepsTheMapInMemoryAndSaysWhatItLacks)
{
  TempFolder folder;
  // The size of the whole map's database, then a bound at half of it.
  MapSession whole(testParams(), SessionOptions{});
  run(whole, 0, kSteps.size());
  whole.save(folder / "whole.db");
  const double whole_mb = static_cast<double>(fs::file_size(folder / "whole.db")) / 1e6;

  const std::string db = folder / "bounded.db";
  SessionOptions options = onDatabase(db);
  options.database_max_mb = whole_mb / 2;
  FrameIndex first_unsaved = -1;
  {
    MapSession session(testParams(), options);
    const auto frames = run(session, 0, kSteps.size());
    // Every frame mapped in memory; from the first failure on, each says what the database lacks.
    EXPECT_EQ(session.map().numFrames(), kSteps.size());
    std::int64_t expected_unsaved = 0;
    for (const SessionFrame& f : frames)
    {
      if (!f.write_error.empty())
      {
        if (first_unsaved < 0)
        {
          first_unsaved = f.result.record.frame;
          EXPECT_NE(f.write_error.find("the disk is full"), std::string::npos) << f.write_error;
          EXPECT_NE(f.write_error.find(db), std::string::npos) << f.write_error;
        }
        ++expected_unsaved;
      }
      EXPECT_EQ(f.unsaved_frames, expected_unsaved);
      EXPECT_EQ(f.first_unsaved, expected_unsaved > 0 ? first_unsaved : -1);
      EXPECT_EQ(f.recovered_frames, 0);
    }
    ASSERT_GT(first_unsaved, 0) << "the bound of " << options.database_max_mb << " MB was never reached";
    EXPECT_TRUE(session.health().behind);
    EXPECT_EQ(session.health().unsaved_frames, static_cast<std::int64_t>(kSteps.size()) - first_unsaved);

    // A save elsewhere holds the whole map, pictures included.
    session.save(folder / "elsewhere.db");
    EXPECT_EQ(framesOf(storedMap(folder / "elsewhere.db")), framesOf(session.pipeline().snapshot()));
    EXPECT_EQ(MapStore(folder / "elsewhere.db", true, testParams().matching).thumbnails().size(),
              session.pipeline().features().size());

    // Closing tries once more, in vain: the bound still holds.
    const SessionClose closed = session.close();
    EXPECT_NE(closed.catch_up_error.find(concat("lacks the last ", session.health().unsaved_frames,
                                                " frames (since frame ", first_unsaved, ")")),
              std::string::npos)
        << closed.catch_up_error;
    EXPECT_TRUE(closed.close_error.empty()) << closed.close_error;
  }
  // The database: intact, with exactly the frames before the fault.
  EXPECT_EQ(test_support::rawSql(db, "PRAGMA integrity_check"), (std::vector<std::vector<std::string>>{ { "ok" } }));
  EXPECT_EQ(storedMap(db).frames.size(), static_cast<std::size_t>(first_unsaved));
  // Without the bound, a new session continues where the database stopped.
  MapSession next(testParams(), onDatabase(db));
  EXPECT_EQ(next.nextFrameIndex(), first_unsaved);
}

TEST(MapSession, TheFirstWriteThatWorksAgainStoresEverythingMissed)
{
  TempFolder folder;
  const std::string db = folder / "full.db";
  MapSession session(testParams(), onDatabase(db));
  run(session, 0, 6);
  // A full disk for a while: a file size limit fails the writes (SIGXFSZ ignored, as the node does).
  struct rlimit old_limit
  {};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  struct rlimit full = old_limit;
  full.rlim_cur = static_cast<rlim_t>(fs::file_size(db) + (fs::exists(db + "-wal") ? fs::file_size(db + "-wal") : 0));
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &full), 0);
  const auto during = run(session, 6, 12);
  ::setrlimit(RLIMIT_FSIZE, &old_limit);
  std::signal(SIGXFSZ, old_handler);
  std::int64_t failed = 0;
  for (const SessionFrame& f : during)
    failed += f.write_error.empty() ? 0 : 1;
  ASSERT_GT(failed, 0) << "no write failed under the file size limit";
  ASSERT_TRUE(session.health().behind);
  const std::int64_t missing = session.health().unsaved_frames;
  const FrameIndex since = session.health().first_unsaved;

  // Room again: the next frame stores itself and everything missed, and says so.
  const auto after = run(session, 12, 13);
  EXPECT_TRUE(after.front().write_error.empty()) << after.front().write_error;
  EXPECT_EQ(after.front().recovered_frames, missing + 1);
  EXPECT_EQ(after.front().recovered_since, since);
  EXPECT_EQ(after.front().unsaved_frames, 0);
  EXPECT_FALSE(session.health().behind);
  run(session, 13, kSteps.size());
  const auto in_memory = framesOf(session.pipeline().snapshot());
  session.close();
  EXPECT_EQ(framesOf(storedMap(db)), in_memory);
  // The pictures of every kept member, those that waited in memory included.
  Pipeline stored(testParams());
  loadMapFile(db, true, stored);
  EXPECT_EQ(MapStore(db, true, testParams().matching).thumbnails().size(), stored.features().size());
}

TEST(MapSession, ReadOnlyAndLocalizationNeedADatabaseAndNeverWriteIt)
{
  TempFolder folder;
  const std::string db = folder / "map.db";
  SessionOptions read_only = onDatabase(db);
  read_only.read_only = true;
  SessionOptions localization = onDatabase(db);
  localization.localization = true;
  const auto errorOf = [](const SessionOptions& options) {
    try
    {
      MapSession session(testParams(), options);
    }
    catch (const std::runtime_error& e)
    {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(errorOf(read_only).find("does not exist"), std::string::npos);
  EXPECT_NE(errorOf(localization).find("mode is localization"), std::string::npos);
  EXPECT_FALSE(fs::exists(db));
  {
    MapSession session(testParams(), onDatabase(db));
    run(session, 0, 6);
  }
  const auto stored = framesOf(storedMap(db));
  const auto modified = fs::last_write_time(db);
  {
    MapSession session(testParams(), read_only);
    EXPECT_TRUE(session.databaseReadOnly());
    run(session, 6, 9);  // mapped in memory only
    EXPECT_EQ(session.map().numFrames(), 9u);
    EXPECT_FALSE(session.health().behind);
    // Pictures: those of the database, and those of the new frames kept in memory.
    for (const auto& entry : session.map().places())
      EXPECT_TRUE(session.thumbnail(entry.second.record.representative).has_value()) << "place " << entry.first;
    EXPECT_THROW(session.save(db), std::runtime_error);  // the file it came from is never replaced
  }
  EXPECT_EQ(framesOf(storedMap(db)), stored);
  EXPECT_EQ(fs::last_write_time(db), modified);
  {
    MapSession session(testParams(), localization);
    EXPECT_TRUE(session.databaseReadOnly());
    EXPECT_EQ(session.startMapping(7000.0), "");  // opened for writing, a new session
    EXPECT_FALSE(session.databaseReadOnly());
    EXPECT_EQ(session.map().session(), 2);
    run(session, 6, 9);
  }
  EXPECT_EQ(storedMap(db).frames.size(), 9u);
  EXPECT_EQ(test_support::rawSql(db, "SELECT id, started_stamp FROM sessions WHERE id = 2"),
            (std::vector<std::vector<std::string>>{ { "2", "7000.0" } }));
}

TEST(MapSession, LabelsResetsLoadsAndSavesKeepTheDatabaseWithTheMap)
{
  TempFolder folder;
  const std::string first = folder / "first.db";
  const std::string second = folder / "second.db";
  {
    MapSession other(testParams(), onDatabase(second));
    run(other, 0, 4);
  }
  MapSession session(testParams(), onDatabase(first));
  run(session, 0, 8);
  std::string error;
  EXPECT_FALSE(session.setLabel(999, "nowhere", error));
  ASSERT_TRUE(session.setLabel(1, "corridor", error));
  EXPECT_EQ(error, "");
  // The live database is always up to date: a save over it is refused.
  EXPECT_THROW(session.save(first), std::runtime_error);
  EXPECT_TRUE(session.isDatabase(first));

  // A writable load: mapping continues into that database, the old one is no longer written.
  const SessionLoad loaded = session.load(second, false, 8000.0);
  EXPECT_TRUE(loaded.continues);
  EXPECT_EQ(loaded.detached, "");  // replaced by the loaded database, not left without one
  EXPECT_TRUE(loaded.warnings.empty());
  EXPECT_TRUE(session.isDatabase(second));
  EXPECT_EQ(session.nextFrameIndex(), 4);
  run(session, 8, 10);
  EXPECT_EQ(session.reset(), "");  // clears the map and the database it maps into
  EXPECT_EQ(session.map().numFrames(), 0u);
  session.close();
  EXPECT_EQ(storedMap(second).frames.size(), 0u);
  const MapSnapshot labelled = storedMap(first);
  ASSERT_NE(labelled.findPlace(1), nullptr);
  EXPECT_EQ(labelled.findPlace(1)->label, "corridor");
  EXPECT_EQ(labelled.frames.size(), 8u);

  // A read-only load keeps no database; the file is never replaced by a save.
  MapSession reader(testParams(), SessionOptions{});
  const SessionLoad read = reader.load(first, true, 9000.0);
  EXPECT_FALSE(read.continues);
  EXPECT_FALSE(reader.hasDatabase());
  EXPECT_TRUE(reader.sourceReadOnly());
  EXPECT_THROW(reader.save(first), std::runtime_error);
  // Its pictures came along: a save elsewhere holds them.
  reader.save(folder / "copy.db");
  EXPECT_EQ(MapStore(folder / "copy.db", true, testParams().matching).thumbnails(),
            MapStore(first, true, testParams().matching).thumbnails());
  // A JSON map holds no features: refused, the map in memory kept.
  reader.save(folder / "map.json");
  EXPECT_THROW(reader.load(folder / "map.json", true, 0.0), std::runtime_error);
  EXPECT_EQ(reader.map().numFrames(), 8u);
}

}  // namespace omni_topo_slam
