// One writer per folder (core/io/folder_lock.h) and stops between units of work
// (core/train/signals.h): a second writer fails at once naming the holder, a dead holder's lock
// is gone with it, and a signal outside a training loop becomes Stopped.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "core/io/folder_lock.h"
#include "core/train/signals.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

// In a child process: 0 when the lock of `dir` is refused naming the parent's pid, 1 when it was
// taken, 2 on any other outcome.
int child_try_lock(const std::string& dir, pid_t holder) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    try {
      const FolderLock l = FolderLock::acquire(dir, "test child");
      ::_exit(1);
    } catch (const Error& e) {
      ::_exit(std::string(e.what()).find("in use by pid " + std::to_string(holder)) != std::string::npos ? 0 : 2);
    } catch (...) {
      ::_exit(2);
    }
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 3;
}

TEST(FolderLock, ASecondWriterFailsAtOnceNamingTheHolder) {
  test::TempDir d;
  {
    const FolderLock held = FolderLock::acquire(d.file("out"), "test");
    EXPECT_TRUE(held.held());
    // The same process again (the demo's stages) shares its lock.
    EXPECT_TRUE(FolderLock::acquire(d.file("out"), "test again").held());
    EXPECT_EQ(child_try_lock(d.file("out"), ::getpid()), 0);
  }
  // Released with its last holder: the next writer gets it.
  EXPECT_EQ(child_try_lock(d.file("out"), ::getpid()), 1);
}

TEST(FolderLock, ADeadHoldersLockIsNotStale) {
  test::TempDir d;
  const pid_t pid = ::fork();
  if (pid == 0) {
    const FolderLock l = FolderLock::acquire(d.file("out"), "dies holding it");
    ::kill(::getpid(), SIGKILL);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_TRUE(fs::exists(d.file("out/.dul.lock")));
  EXPECT_TRUE(FolderLock::acquire(d.file("out"), "after the death").held());
}

TEST(FolderLock, TemporariesOfAKilledRunAreRemovedAndNothingElse) {
  test::TempDir d;
  test::write_text(d.file("out/a/.x.png.tmp-Ab12Cd"), "half");
  test::write_text(d.file("out/.y.json.tmp-99"), "half");
  test::write_text(d.file("out/a/x.png"), "whole");
  test::write_text(d.file("out/notes.tmp-1"), "not ours: no leading dot");
  EXPECT_EQ(remove_stale_temporaries(d.file("out")), 2);
  EXPECT_TRUE(fs::exists(d.file("out/a/x.png")));
  EXPECT_TRUE(fs::exists(d.file("out/notes.tmp-1")));
  EXPECT_FALSE(fs::exists(d.file("out/a/.x.png.tmp-Ab12Cd")));
}

TEST(StopSignals, ASignalBecomesStoppedOutsideATrainingLoopOnly) {
  install_stop_handlers();
  ::raise(SIGTERM);
  ASSERT_TRUE(stop_requested());
  {
    const TrainingStopScope in_loop;
    EXPECT_NO_THROW(throw_if_stopped("inside"));  // the loop checkpoints first
  }
  try {
    throw_if_stopped("priors");
    ADD_FAILURE() << "expected Stopped";
  } catch (const Stopped& e) {
    EXPECT_EQ(e.signal, SIGTERM);
    EXPECT_NE(std::string(e.what()).find("priors: stopped by signal 15"), std::string::npos) << e.what();
  }
  clear_stop_request();
  ::signal(SIGTERM, SIG_DFL);
}

}  // namespace
}  // namespace dul
