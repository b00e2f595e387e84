// Helpers shared by the test suites: scratch folders, files, and running the dul executable.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

namespace dul::test {

// A fresh folder under $DUL_TEST_TMP (or /tmp), removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

void write_text(const std::string& path, const std::string& text);
void write_bytes(const std::string& path, const std::string& bytes);
std::string read_text(const std::string& path);
// Flips the low bit of the byte `from_end` bytes before the end of the file, in place.
void flip_byte_from_end(const std::string& path, int from_end);

struct CliResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};
// The text as one single-quoted shell word.
std::string shell_quote(const std::string& s);

// Runs the built `dul` (the router) with the given arguments (each shell-quoted), or
// another executable such as dul_torch_exe().
CliResult run_dul(const std::vector<std::string>& args, const std::string& exe = "");
// The full executable beside `dul`.
std::string dul_torch_exe();

// Path of a file in the source tree.
std::string source_path(const std::string& rel);

// Every plugin name that the project's own sources declare (a PluginSchema in an *_options.h, or
// a Registration with its own name; not tests/, not third_party/), per family ("loss", ...): the
// list the linked registries must match, derived rather than kept by hand.
std::map<std::string, std::set<std::string>> registrations_in_sources();

// ../shared beside the checkout (real sample data), or "" when absent.
std::string shared_dir();

// The interpreter of the Python references: $DUL_REFERENCE_PYTHON, else Debian's /usr/bin/python3
// (torch 1.13 and its torchvision). scripts/parity.sh points it at a virtual environment holding
// PyPI's current torch, torchvision, diffusers, peft and tensorboard.
std::string reference_python();
// Whether that interpreter can `import <modules>` (a comma-separated list).
bool python_can_import(const std::string& modules);
// Whether it can import torch and torchvision (the parity references).
bool have_python_torch();
// Runs that interpreter with a script from tests/reference/ and arguments; returns its exit code.
// PYTHONPATH includes tests/reference/ (for st.py).
int run_reference(const std::string& script, const std::vector<std::string>& args);
// The same for a script anywhere (e.g. source_path("scripts/export_lama.py")).
int run_python(const std::string& script_path, const std::vector<std::string>& args);

}  // namespace dul::test
