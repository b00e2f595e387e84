// Inputs that must be refused at once, run through the CLI as a user would (issue 37's
// reproducers): images by their declared size, configs and label files by type and size,
// numbers by range, and `data check` failing where the dataset is not what its layout says.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <tuple>
#include <vector>

#include "core/io/folder_lock.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

using test::run_dul;
using test::TempDir;

bool mentions(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

void expect_refused(const test::CliResult& r, const std::string& what, int code = 1) {
  EXPECT_EQ(r.exit_code, code) << r.err;
  EXPECT_TRUE(mentions(r.err + r.out, what)) << "expected '" << what << "' in:\n" << r.err << r.out;
  EXPECT_FALSE(mentions(r.err, "internal error")) << r.err;
}

// A JPEG of a few dozen bytes whose frame header declares width x height.
std::string jpeg_declaring(int width, int height) {
  std::string b = "\xFF\xD8\xFF\xC0";
  b += std::string("\x00\x11\x08", 3);
  b += static_cast<char>(height >> 8);
  b += static_cast<char>(height & 0xFF);
  b += static_cast<char>(width >> 8);
  b += static_cast<char>(width & 0xFF);
  b += std::string("\x03\x01\x22\x00\x02\x11\x01\x03\x11\x01", 10);
  return b + "\xFF\xD9";
}

// A PNG signature and IHDR declaring width x height, then IEND (no image data at all).
std::string png_declaring(uint32_t width, uint32_t height) {
  auto be32 = [](uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                       static_cast<char>(v)};
  };
  std::string b = "\x89PNG\r\n\x1A\n";
  b += be32(13) + "IHDR" + be32(width) + be32(height) + std::string("\x08\x02\x00\x00\x00", 5) + be32(0);
  return b + be32(0) + "IEND" + "\xAE\x42\x60\x82";
}

// The tiny world once per test; each test edits a copy of it.
std::string tiny_copy(const TempDir& d) {
  static const TempDir world;
  static const bool made = run_dul({"synth", "--preset", "tiny", "--out", world.file("w")}).exit_code == 0;
  EXPECT_TRUE(made);
  fs::copy(world.file("w"), d.file("w"), fs::copy_options::recursive);
  return d.file("w");
}

std::string first_place(const std::string& dir) {
  std::vector<std::string> places;
  for (const auto& e : fs::directory_iterator(dir)) places.push_back(e.path().filename().string());
  std::sort(places.begin(), places.end());
  return places.front();
}

test::CliResult data_check(const std::string& root, const std::string& format = "university1652") {
  return run_dul({"data", "check", "--root", root, "--format", format, "--quick"});
}

TEST(BoundedInputs, AnImageDeclaringMorePixelsThanTheBudgetIsRefusedByItsHeader) {
  TempDir d;
  const std::string w = tiny_copy(d);
  const std::string place = w + "/train/drone/" + first_place(w + "/train/drone");
  test::write_bytes(place + "/image-01.jpeg", jpeg_declaring(30000, 30000));
  test::write_bytes(place + "/image-02.jpeg", png_declaring(20000, 20000));  // a PNG by its bytes
  const auto r = data_check(w);
  expect_refused(r, "image-01.jpeg: the jpeg header declares 30000 x 30000 pixels");
  EXPECT_TRUE(mentions(r.out, "image-02.jpeg: the png header declares 20000 x 20000 pixels")) << r.out;
  EXPECT_TRUE(mentions(r.out, "DUL_MAX_IMAGE_PIXELS")) << r.out;
  // The budget is a switch: raised, the header passes (and the fake then fails to decode).
  const auto priors = run_dul({"priors", "--images", place, "--out", d.file("p")});
  EXPECT_EQ(priors.exit_code, 1) << priors.err;
  EXPECT_TRUE(mentions(priors.err + priors.out, "30000 x 30000")) << priors.err << priors.out;
  EXPECT_FALSE(fs::exists(d.file("p/image-01.canny.png")));
}

TEST(BoundedInputs, DataCheckFailsOnAMissingRootAFileAndTheWrongFormat) {
  TempDir d;
  expect_refused(data_check(d.file("nowhere")), "does not exist");
  test::write_text(d.file("f"), "x\n");
  expect_refused(data_check(d.file("f")), "is a file, not a folder");
  const std::string w = tiny_copy(d);
  expect_refused(data_check(w, "sues200"), "none of the sues200 layout's splits is there");
  fs::create_directories(d.file("empty/train/drone"));
  fs::create_directories(d.file("empty/train/satellite"));
  expect_refused(data_check(d.file("empty")), "train drone: no places");
}

TEST(BoundedInputs, AStrayFolderIsNamedAndSkippedNotTheWholeSplit) {
  TempDir d;
  const std::string w = tiny_copy(d);
  const auto before = data_check(w);
  ASSERT_EQ(before.exit_code, 0) << before.out << before.err;
  fs::create_directories(w + "/train/drone/.ipynb_checkpoints");
  const auto r = data_check(w);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(mentions(r.out, ".ipynb_checkpoints: not a place folder")) << r.out;
  // The counts are those without it.
  auto table = [](const std::string& out) { return out.substr(0, out.find("\n", out.find("gallery_satellite"))); };
  EXPECT_EQ(table(r.out), table(before.out));
}

TEST(BoundedInputs, APlaceWithoutItsSatelliteFailsTheCheckAndThePriors) {
  TempDir d;
  const std::string w = tiny_copy(d);
  const std::string place = first_place(w + "/train/satellite");
  fs::remove_all(w + "/train/satellite/" + place);
  expect_refused(data_check(w), "place " + place + " has drone images but no satellite image");
  expect_refused(run_dul({"priors", "--dataset", w, "--format", "university1652", "--out", d.file("p")}),
                 "no satellite image");
}

TEST(BoundedInputs, APlaceIdTooLongForALabelIsNamed) {
  TempDir d;
  const std::string w = tiny_copy(d);
  const std::string place = first_place(w + "/train/drone");
  fs::rename(w + "/train/drone/" + place, w + "/train/drone/99999999999999999999");
  expect_refused(data_check(w), "99999999999999999999: place id of 20 digits");
}

TEST(BoundedInputs, ImageEntriesThatAreNotRegularFilesAreNamed) {
  TempDir d;
  const std::string w = tiny_copy(d);
  const std::string place = w + "/train/drone/" + first_place(w + "/train/drone");
  fs::create_directory(place + "/folder.jpeg");
  ASSERT_EQ(::mkfifo((place + "/fifo.jpeg").c_str(), 0600), 0);
  fs::create_symlink(place + "/gone.jpeg", place + "/dangling.jpeg");
  fs::create_symlink("/dev/zero", place + "/zero.jpeg");
  const auto r = data_check(w);
  expect_refused(r, "dangling.jpeg: an image entry that is a dangling link");  // the first in name order
  // Under on_bad_sample: error the first one stops the scan, naming how many more there are.
  EXPECT_TRUE(mentions(r.out, "and 3 more")) << r.out;
  // Under skip every one is listed.
  const auto all = run_dul({"data", "check", "--config", test::source_path("configs/base.yaml"),
                            "data.type=university1652", "data.root=" + w, "data.on_bad_sample=skip", "--quick"});
  EXPECT_EQ(all.exit_code, 1) << all.out << all.err;
  for (const std::string what :
       {"fifo.jpeg: an image entry that is a FIFO", "folder.jpeg: an image entry that is a folder",
        "zero.jpeg: an image entry that is a device"})
    EXPECT_TRUE(mentions(all.out, what)) << what << " in\n" << all.out;
}

TEST(BoundedInputs, ConfigsThatAreNotRegularFilesOrTooLargeAreRefusedByName) {
  TempDir d;
  fs::create_directory(d.file("dir.yaml"));
  expect_refused(run_dul({"config", d.file("dir.yaml")}),
                 "dir.yaml: the config file is a directory, not a regular file");
  expect_refused(run_dul({"config", "/dev/zero"}), "/dev/zero: the config file is a character device");
  ASSERT_EQ(::mkfifo(d.file("fifo.yaml").c_str(), 0600), 0);
  expect_refused(run_dul({"config", d.file("fifo.yaml")}), "fifo.yaml: the config file is a FIFO");
  test::write_text(d.file("big.yaml"), "a: " + std::string(2 << 20, 'x') + "\n");
  expect_refused(run_dul({"config", d.file("big.yaml")}), "over the limit of 1048576");
  // A `_base_` that is a directory names the file and line that include it.
  test::write_text(d.file("c.yaml"), "_base_: " + d.file("dir.yaml") + "\n");
  expect_refused(run_dul({"config", d.file("c.yaml")}), d.file("c.yaml") + ":1");
}

TEST(BoundedInputs, NumbersOutOfRangeNameTheirOption) {
  expect_refused(run_dul({"config", test::source_path("configs/base.yaml"), "train.epochs=9223372036854775807"}),
                 "epochs");
  expect_refused(run_dul({"--threads", "100000", "plugins"}), "--threads", 2);
  expect_refused(run_dul({"--threads", "99999999999", "plugins"}), "--threads", 2);
  expect_refused(run_dul({"train", test::source_path("configs/base.yaml"), "--nproc", "0"}), "--nproc", 2);
  TempDir d;
  const std::string w = tiny_copy(d);
  for (const std::string shard : {"0/2extra", "1/99999999999", "2/2", "-1/2", "x"})
    expect_refused(
        run_dul({"priors", "--dataset", w, "--format", "university1652", "--out", d.file("p"), "--shard", shard}),
        "--shard " + shard);
  // Bad values of the environment's numbers name the variable (set here, inherited by dul).
  ::setenv("DUL_THREADS", "abc", 1);
  const auto env = run_dul({"synth", "--preset", "tiny", "--out", d.file("w2")});
  ::unsetenv("DUL_THREADS");
  expect_refused(env, "DUL_THREADS='abc'");
  ::setenv("DUL_MAX_IMAGE_PIXELS", "-3", 1);
  const auto budget = data_check(w);
  ::unsetenv("DUL_MAX_IMAGE_PIXELS");
  expect_refused(budget, "DUL_MAX_IMAGE_PIXELS='-3'");
}

// The variables that take one of a few words go through the same parser (env_choice): a value
// outside them names the variable and what it takes, in dul-lite and dul-torch alike.
TEST(BoundedInputs, ChoiceVariablesNameWhatTheyTake) {
  const std::vector<std::tuple<const char*, const char*, std::vector<std::string>>> cases = {
      {"DUL_PROGRESS", "2", {"plugins"}},
      {"DUL_LOG_LEVEL", "loud", {"plugins"}},
      {"DUL_OP_SHARES", "shape", {"synth", "--preset", "tiny", "--out", "/nonexistent/never-written"}},
  };
  for (const auto& [name, value, args] : cases) {
    SCOPED_TRACE(std::string(name) + "=" + value);
    ::setenv(name, value, 1);
    const auto r = run_dul(args);
    ::unsetenv(name);
    expect_refused(r, std::string(name) + "='" + value + "': expected ");
  }
}

TEST(OneWriter, ASecondWriterOfAnOutFolderFailsAtOnceNamingTheHolder) {
  TempDir d;
  const std::string w = tiny_copy(d);
  const FolderLock held = FolderLock::acquire(d.file("p"), "this test");
  expect_refused(
      run_dul({"priors", "--images", w + "/train/drone/" + first_place(w + "/train/drone"), "--out", d.file("p")}),
      "in use by pid " + std::to_string(::getpid()));
}

TEST(OneWriter, TemporariesOfAKilledPriorsRunAreRemovedByTheNext) {
  TempDir d;
  const std::string w = tiny_copy(d);
  test::write_text(d.file("p/.image-01.canny.png.tmp-dead01"), "half a file");
  const auto r =
      run_dul({"priors", "--images", w + "/train/drone/" + first_place(w + "/train/drone"), "--out", d.file("p")});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(d.file("p/.image-01.canny.png.tmp-dead01")));
}

TEST(OneWriter, SigtermStopsALongCommandWith143) {
  TempDir d;
  // The demo world takes about a minute; the stop comes once its first place is written (so
  // after the command's handlers are in place, however slow the start), or after 60 s.
  const std::string w = test::shell_quote(d.file("w"));
  const std::string script = test::shell_quote(std::string(DUL_EXE)) + " synth --preset demo --out " + w +
                             " >/dev/null 2>" + test::shell_quote(d.file("err")) +
                             " & pid=$!; for i in $(seq 300); do [ -n \"$(find " + w +
                             " -type f -name '*.jpeg' 2>/dev/null | head -n1)\" ] && break; sleep 0.2; done; kill "
                             "-TERM $pid; wait $pid; echo $? >" +
                             test::shell_quote(d.file("rc"));
  ASSERT_EQ(std::system(script.c_str()), 0);
  EXPECT_EQ(test::read_text(d.file("rc")), "143\n") << test::read_text(d.file("err"));
  EXPECT_TRUE(mentions(test::read_text(d.file("err")), "stopped by signal 15")) << test::read_text(d.file("err"));
}

}  // namespace
}  // namespace dul
