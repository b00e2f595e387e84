// dul: the router. It links neither LibTorch nor OpenCV, so it starts in about a millisecond,
// and hands the command line, unchanged, to one of the two executables beside it (execv: the
// same process id, the same exit status): dul-lite (apps/lite_main.cc, no LibTorch) for the
// commands that need no tensors (plugins, config, data check, weights inspect and diff, the
// help), dul-torch (apps/torch_main.cc) for every other. It knows the commands from their
// declarations (apps/cmd_*.h, apps/command.h). docs/performance.md has the start-up times.
// dul-torch starts with two process settings in its environment (below): the heap in huge
// pages, and OpenBLAS's idle threads put to sleep soon.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "apps/command.h"
#include "apps/global_options.h"
#include "core/runtime/env_switch.h"

namespace {

namespace fs = std::filesystem;

// Whether dul-lite runs this command line (the declaration's `lite`). Global options come
// before the command; `--help` before it is dul-lite's too (it lists every command).
bool runs_here(int argc, char** argv) {
  int i = 1;
  while (i < argc) {
    const int words = dul::apps::global_option_words(argc, argv, i);
    if (words == 0) break;
    i += words;
  }
  if (i >= argc) return true;  // the help, or the usage error of no command
  const std::string cmd = argv[i];
  std::string sub;  // the first word after the command
  for (int j = i + 1; j < argc && sub.empty(); ++j)
    if (argv[j][0] != '-') sub = argv[j];
  for (const auto& c : dul::apps::declared_commands())
    if (cmd == c.name) return dul::apps::runs_in_lite(c, sub);
  return true;  // an unknown command: dul-lite's usage error names the commands
}

// `name` beside this executable.
std::string beside_me(const char* name) {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ((ec ? fs::path("dul") : self).parent_path() / name).string();
}

// Large heap blocks in transparent huge pages: with the tunable glibc.malloc.hugetlb=1, glibc
// advises the kernel (madvise) to back the heap it grows with 2 MiB pages, where the system's
// THP mode is `madvise` or `always`. A fresh 4 KiB page is slow to touch on these machines, a
// huge page much less per byte (the measurements: docs/performance.md, "Memory"). glibc reads
// tunables only when a process starts, hence here,
// before dul-torch starts. A GLIBC_TUNABLES that already names the tunable is left as it is;
// DUL_HUGE_PAGES=0 leaves the environment alone.
void ask_for_huge_pages() {
  if (!dul::env_switch_on("DUL_HUGE_PAGES")) return;
  const char* now = std::getenv("GLIBC_TUNABLES");
  std::string tunables = now ? now : "";
  if (tunables.find("glibc.malloc.hugetlb") != std::string::npos) return;
  tunables += (tunables.empty() ? "" : ":") + std::string("glibc.malloc.hugetlb=1");
  ::setenv("GLIBC_TUNABLES", tunables.c_str(), 1);
}

// OpenBLAS's worker threads spin for 2^28 cycles after each call before they sleep. LibTorch's
// own operators run on OpenMP threads on the same cores, so after every matrix product its
// convolutions, norms and element-wise ops competed with a spinning thread; 2^12 cycles make
// them sleep at once (the per-operator times before and after: docs/performance.md). OpenBLAS
// reads it when it is loaded, hence here. An OPENBLAS_THREAD_TIMEOUT already set stands.
void quiet_idle_blas_threads() { ::setenv("OPENBLAS_THREAD_TIMEOUT", "12", /*overwrite=*/0); }

}  // namespace

int main(int argc, char** argv) {
  bool lite = true;
  try {
    lite = runs_here(argc, argv);
    if (!lite) ask_for_huge_pages();
  } catch (const dul::Error& e) {  // a bad switch or declaration: named, as every dul error is
    std::fprintf(stderr, "dul: %s\n", e.what());
    return 1;
  }
  if (!lite) quiet_idle_blas_threads();
  const std::string exe = beside_me(lite ? "dul-lite" : "dul-torch");
  ::execv(exe.c_str(), argv);
  std::fprintf(stderr, "dul: cannot run %s: %s (it is built beside dul: cmake --build --preset release)\n", exe.c_str(),
               std::strerror(errno));
  return 1;
}
