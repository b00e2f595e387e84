#include "tests/test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace fs = std::filesystem;

namespace dul::test {
std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

TempDir::TempDir() {
  const char* base = std::getenv("DUL_TEST_TMP");
  fs::path root = base && *base ? fs::path(base) : fs::temp_directory_path();
  fs::create_directories(root);
  std::string tmpl = (root / "dul-test-XXXXXX").string();
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  if (!::mkdtemp(buf.data())) throw std::runtime_error("mkdtemp failed in " + root.string());
  path_ = buf.data();
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

void write_text(const std::string& path, const std::string& text) { write_bytes(path, text); }

void write_bytes(const std::string& path, const std::string& bytes) {
  fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path());
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path);
}

void flip_byte_from_end(const std::string& path, int from_end) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(-from_end, std::ios::end);
  char c = 0;
  f.read(&c, 1);
  c = static_cast<char>(c ^ 0x01);
  f.seekp(-from_end, std::ios::end);
  f.write(&c, 1);
  if (!f) throw std::runtime_error("cannot flip a byte of " + path);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string dul_torch_exe() { return (fs::path(DUL_EXE).parent_path() / "dul-torch").string(); }

CliResult run_dul(const std::vector<std::string>& args, const std::string& exe) {
  TempDir tmp;
  const std::string out_path = tmp.file("out"), err_path = tmp.file("err");
  std::string cmd = shell_quote(exe.empty() ? std::string(DUL_EXE) : exe);
  for (const auto& a : args) cmd += " " + shell_quote(a);
  cmd += " >" + shell_quote(out_path) + " 2>" + shell_quote(err_path);
  int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = read_text(out_path);
  r.err = read_text(err_path);
  return r;
}

std::string source_path(const std::string& rel) { return std::string(DUL_SOURCE_DIR) + "/" + rel; }

std::string shared_dir() {
  fs::path p = fs::path(DUL_SOURCE_DIR).parent_path() / "shared";
  if (const char* env = std::getenv("DUL_SHARED_DIR"); env && *env) p = env;
  return fs::exists(p / "data") ? p.string() : std::string();
}

}  // namespace dul::test

namespace dul::test {

std::string reference_python() {
  const char* env = std::getenv("DUL_REFERENCE_PYTHON");
  return env && *env ? std::string(env) : std::string("/usr/bin/python3");
}

bool python_can_import(const std::string& modules) {
  static std::map<std::string, bool> known;  // each probe starts an interpreter: once per list
  auto it = known.find(modules);
  if (it != known.end()) return it->second;
  const std::string cmd =
      shell_quote(reference_python()) + " -c " + shell_quote("import " + modules) + " >/dev/null 2>&1";
  return known[modules] = std::system(cmd.c_str()) == 0;
}

bool have_python_torch() { return python_can_import("torch, torchvision"); }

int run_reference(const std::string& script, const std::vector<std::string>& args) {
  return run_python(source_path("tests/reference/" + script), args);
}

int run_python(const std::string& script_path, const std::vector<std::string>& args) {
  std::string cmd = "PYTHONPATH=" + shell_quote(source_path("tests/reference")) + " " +
                    shell_quote(reference_python()) + " " + shell_quote(script_path);
  for (const auto& a : args) cmd += " " + shell_quote(a);
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

std::map<std::string, std::set<std::string>> registrations_in_sources() {
  namespace fs = std::filesystem;
  // The schemas in *_options.h (`PluginSchema<O> k("family", "name", ...)`) and the combined
  // form (`Registration<XFamily, O> k("name", "doc", make)`).
  const std::regex schema(R"re(PluginSchema<\s*\w+\s*>\s+\w+\(\s*"(\w+)",\s*"([^"]+)")re");
  const std::regex reg(R"re(Registration<\s*(\w+)Family\s*,[^>]*>\s+\w+\(\s*"([^"]+)")re");
  std::map<std::string, std::set<std::string>> out;
  const fs::path root = source_path("");
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    const std::string name = it->path().filename().string();
    if (it->is_directory()) {
      // Not the tests' own plugins, vendored code, build trees or hidden folders (.git).
      if (it.depth() == 0 &&
          (name == "tests" || name == "third_party" || name.rfind("build", 0) == 0 || name[0] == '.'))
        it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file() || (it->path().extension() != ".cc" && it->path().extension() != ".h")) continue;
    const std::string text = read_text(it->path().string());
    for (std::sregex_iterator m(text.begin(), text.end(), schema), end; m != end; ++m) out[(*m)[1]].insert((*m)[2]);
    for (std::sregex_iterator m(text.begin(), text.end(), reg), end; m != end; ++m) {
      std::string family = (*m)[1];
      for (auto& c : family) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      out[family].insert((*m)[2]);
    }
  }
  return out;
}

}  // namespace dul::test
