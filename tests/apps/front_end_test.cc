// The router `dul` and dul-lite: no LibTorch; the commands that need no tensors answered
// exactly as dul-torch answers them; every other command handed to dul-torch.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <regex>

#include "core/io/safetensors.h"
#include "tests/test_util.h"

namespace dul {
namespace {

std::string command_output(const std::string& cmd) {
  std::string out;
  if (FILE* p = ::popen(cmd.c_str(), "r")) {
    char buf[4096];
    for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    ::pclose(p);
  }
  return out;
}

// dul (the router) and dul-lite: no LibTorch; the router not even OpenCV.
TEST(FrontEnd, LinksNoLibTorch) {
  const std::string dir = std::filesystem::path(DUL_EXE).parent_path().string();
  for (const std::string exe : {"dul", "dul-lite"}) {
    const std::string libs = command_output("ldd " + dir + "/" + exe);
    ASSERT_NE(libs.find("libc.so"), std::string::npos) << exe << ": " << libs;
    EXPECT_EQ(libs.find("libtorch"), std::string::npos) << exe << ": " << libs;
    EXPECT_EQ(libs.find("libc10"), std::string::npos) << exe << ": " << libs;
    EXPECT_EQ(libs.find("libdul"), std::string::npos) << exe << ": " << libs;
    if (exe == "dul") EXPECT_EQ(libs.find("libopencv"), std::string::npos) << libs;
  }
}

// Without what differs by design: the log's clock and the program name in the usage lines.
test::CliResult normalized(test::CliResult r) {
  static const std::regex clock(R"(\[\d\d:\d\d:\d\d\.\d+\] )");
  static const std::regex program("apps/dul-torch");
  for (std::string* t : {&r.out, &r.err})
    *t = std::regex_replace(std::regex_replace(*t, clock, ""), program, "apps/dul");
  return r;
}

// Same stdout, stderr and exit status from both executables.
void expect_same(const std::vector<std::string>& args) {
  const test::CliResult front = normalized(test::run_dul(args));
  const test::CliResult full = normalized(test::run_dul(args, test::dul_torch_exe()));
  std::string line;
  for (const auto& a : args) line += " " + a;
  EXPECT_EQ(front.exit_code, full.exit_code) << line << "\n" << front.err << "\n" << full.err;
  EXPECT_EQ(front.out, full.out) << line;
  EXPECT_EQ(front.err, full.err) << line;
  EXPECT_FALSE(front.out.empty() && front.err.empty()) << line;
}

TEST(FrontEnd, AnswersLikeTheFullExecutable) {
  expect_same({"plugins"});
  expect_same({"plugins", "--family", "module"});
  expect_same({"config", "--schema", "all", "--markdown"});
  expect_same({"config", "builtin:configs/demo/train.yaml"});
  expect_same({"config", "builtin:configs/demo/train.yaml", "model.lora.rank=0"});  // a validate() error
  expect_same({"config", "builtin:configs/demo/train.yaml", "model.vae.no_such_key=1"});
  expect_same({"config", "--schema", "module/controlnet"});
  expect_same({"config", "--help"});
  expect_same({"--help"});
  expect_same({});
  expect_same({"no-such-command"});
}

TEST(FrontEnd, InspectsWeightsAndChecksData) {
  test::TempDir d;
  const std::vector<float> zeros(6, 0.0f);
  write_safetensors(d.file("w.safetensors"), {{"a.weight", DType::F32, {2, 3}, zeros.data()}}, {{"format", "pt"}});
  expect_same({"weights", "inspect", "--metadata", d.file("w.safetensors")});
  expect_same({"weights", "diff", d.file("w.safetensors"), d.file("w.safetensors")});
  test::write_text(d.file("bad.safetensors"), "not a safetensors file");
  expect_same({"weights", "inspect", d.file("bad.safetensors")});
  expect_same({"data", "check", "--root", d.file("no-dataset"), "--quick"});
}

TEST(FrontEnd, HandsOtherCommandsToTheFullExecutable) {
  const test::CliResult r = test::run_dul({"weights", "keys", "--module", "lora", "--preset", "tiny"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("lora_A"), std::string::npos) << r.out;
  const test::CliResult help = test::run_dul({"train", "--help"});
  EXPECT_EQ(help.exit_code, 0) << help.err;
  EXPECT_EQ(help.out, normalized(test::run_dul({"train", "--help"}, test::dul_torch_exe())).out);
}

// The router starts dul-torch with glibc's huge-page tunable (apps/router_main.cc), unless
// DUL_HUGE_PAGES=0, and OpenBLAS's thread timeout; dul-torch reports both in its runtime line
// at --log-level debug.
TEST(FrontEnd, StartsTheFullExecutableWithHeapHugePagesAndQuietBlasThreads) {
  const char* had = std::getenv("GLIBC_TUNABLES");
  const std::string saved = had ? had : "";
  ::unsetenv("GLIBC_TUNABLES");
  const char* had_timeout = std::getenv("OPENBLAS_THREAD_TIMEOUT");
  const std::string saved_timeout = had_timeout ? had_timeout : "";
  ::unsetenv("OPENBLAS_THREAD_TIMEOUT");
  const std::vector<std::string> args = {"--log-level", "debug", "weights",  "keys",
                                         "--module",    "lora",  "--preset", "tiny"};
  const std::string not_asked = "heap huge pages off (GLIBC_TUNABLES does not set";
  const test::CliResult routed = test::run_dul(args);
  EXPECT_EQ(routed.exit_code, 0) << routed.err;
  EXPECT_NE(routed.err.find("heap huge pages "), std::string::npos) << routed.err;
  EXPECT_EQ(routed.err.find(not_asked), std::string::npos) << routed.err;
  EXPECT_NE(routed.err.find("OPENBLAS_THREAD_TIMEOUT 12,"), std::string::npos) << routed.err;
  const test::CliResult direct = test::run_dul(args, test::dul_torch_exe());
  EXPECT_NE(direct.err.find(not_asked), std::string::npos) << direct.err;
  EXPECT_NE(direct.err.find("OPENBLAS_THREAD_TIMEOUT unset"), std::string::npos) << direct.err;
  ::setenv("OPENBLAS_THREAD_TIMEOUT", "20", 1);  // the user's value stands
  EXPECT_NE(test::run_dul(args).err.find("OPENBLAS_THREAD_TIMEOUT 20,"), std::string::npos);
  ::unsetenv("OPENBLAS_THREAD_TIMEOUT");
  ::setenv("DUL_HUGE_PAGES", "0", 1);
  const test::CliResult off = test::run_dul(args);
  ::unsetenv("DUL_HUGE_PAGES");
  EXPECT_NE(off.err.find(not_asked), std::string::npos) << off.err;
  if (had) ::setenv("GLIBC_TUNABLES", saved.c_str(), 1);
  if (had_timeout) ::setenv("OPENBLAS_THREAD_TIMEOUT", saved_timeout.c_str(), 1);
}

}  // namespace
}  // namespace dul
