// Reproducers of malformed input and out-of-domain options, run through the CLI as a user would:
// each must end with exit 1 and a message that names the file or the key, never a crash, an
// "internal error" or a huge allocation.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>

#include "core/formats/npy.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

using test::run_dul;
using test::TempDir;

bool has_text(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// A clear failure: exit 1, the message names `what`, and it is not reported as a bug.
void expect_clear_error(const test::CliResult& r, const std::string& what) {
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(has_text(r.err, what)) << "expected '" << what << "' in:\n" << r.err;
  EXPECT_FALSE(has_text(r.err, "internal error")) << r.err;
}

std::string base_yaml() { return test::source_path("configs/base.yaml"); }

TEST(Hardening, TensorBoardEveryZeroStepsIsRejectedByConfig) {
  TempDir d;
  test::write_text(d.file("c.yaml"),
                   "_base_: " + base_yaml() + "\nhooks:\n  - lr_schedule\n  - {type: tensorboard, every_steps: 0}\n");
  const auto r = run_dul({"config", d.file("c.yaml")});
  expect_clear_error(r, "every_steps");
  EXPECT_TRUE(has_text(r.err, d.file("c.yaml") + ":4")) << r.err;
}

TEST(Hardening, OutOfDomainOptionsAreRejectedByConfig) {
  for (const std::string o : {"model.projector.heads=0", "model.projector.tokens=-1", "optim.lr=.inf", "optim.lr=.nan",
                              "optim.lr=1e999", "model.cond_encoder.width=0"}) {
    SCOPED_TRACE(o);
    const auto r = run_dul({"config", base_yaml(), o});
    const std::string key = o.substr(o.rfind('.', o.find('=')) + 1, o.find('=') - o.rfind('.', o.find('=')) - 1);
    expect_clear_error(r, key);
  }
  TempDir d;
  test::write_text(d.file("c.yaml"), "_base_: " + base_yaml() + "\nhooks:\n  - {type: checkpoint, every_steps: -5}\n");
  expect_clear_error(run_dul({"config", d.file("c.yaml")}), "every_steps");
}

// .npy with a hand-written header (format 1.0) and `data_bytes` zero bytes after it.
void write_npy_with_header(const std::string& path, const std::string& dict, size_t data_bytes) {
  std::string h = dict;
  const size_t total = 10 + h.size() + 1;
  h.append((64 - total % 64) % 64, ' ');
  h += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(h.size() & 0xff);
  out += static_cast<char>(h.size() >> 8);
  out += h;
  out.append(data_bytes, '\0');
  test::write_bytes(path, out);
}

TEST(Hardening, MalformedNpyHeadersNameTheFile) {
  TempDir d;
  const std::vector<float> ok(8, 0.5f);
  write_npy_f32(d.file("g.npy"), ok.data(), {2, 4});
  const std::vector<int64_t> labels{0, 1};
  write_npy_i64(d.file("gl.npy"), labels.data(), {2});
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (2, x4), }", "shape entry"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999999, 4), }", "shape entry"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (-2, 4), }", "shape entry"},
      {"{'descr': '<fx', 'fortran_order': False, 'shape': (2, 4), }", "dtype"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (100000000, 2), }", "truncated"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (4611686018427387904, 4), }", "overflows"},
  };
  for (const auto& [dict, what] : cases) {
    SCOPED_TRACE(dict);
    write_npy_with_header(d.file("q.npy"), dict, 32);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = run_dul({"eval-descriptors", "--query", d.file("q.npy"), "--query-labels", d.file("gl.npy"),
                            "--gallery", d.file("g.npy"), "--gallery-labels", d.file("gl.npy")});
    expect_clear_error(r, d.file("q.npy"));
    EXPECT_TRUE(has_text(r.err, what)) << r.err;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
    // The same header as labels goes through the other reader.
    const auto l = run_dul({"eval-descriptors", "--query", d.file("g.npy"), "--query-labels", d.file("q.npy"),
                            "--gallery", d.file("g.npy"), "--gallery-labels", d.file("gl.npy")});
    expect_clear_error(l, d.file("q.npy"));
  }
}

TEST(Hardening, SafetensorsShapeWhosePartialProductOverflowsIsRejected) {
  TempDir d;
  const std::string header = R"({"w":{"dtype":"F32","shape":[3,4611686018427387904,0],"data_offsets":[0,0]}})";
  std::string bytes;
  uint64_t n = header.size();
  for (int k = 0; k < 8; ++k) bytes += static_cast<char>((n >> (8 * k)) & 0xff);
  bytes += header;
  test::write_bytes(d.file("w.safetensors"), bytes);
  const auto r = run_dul({"weights", "inspect", d.file("w.safetensors")});
  expect_clear_error(r, d.file("w.safetensors"));
  EXPECT_TRUE(has_text(r.err, "too large")) << r.err;
}

// a<k>: ten aliases of a<k-1>: a 300-byte file that expands to 10^10 nodes.
std::string fmt_alias(int k) {
  std::string line = "a" + std::to_string(k) + ": &a" + std::to_string(k) + " [";
  for (int j = 0; j < 10; ++j) line += (j ? ", *a" : "*a") + std::to_string(k - 1);
  return line + "]\n";
}

TEST(Hardening, YamlAliasBombStopsQuickly) {
  TempDir d;
  std::string y = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int k = 1; k < 10; ++k) y += fmt_alias(k);
  test::write_text(d.file("bomb.yaml"), y);
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = run_dul({"config", d.file("bomb.yaml")});
  expect_clear_error(r, d.file("bomb.yaml"));
  EXPECT_TRUE(has_text(r.err, "nodes")) << r.err;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
}

TEST(Hardening, AnUnwritableRunFolderIsAClearError) {
  TempDir d;
  test::write_text(d.file("file"), "not a folder\n");
  // As root no permission stops a write, so the folder is made impossible: a path through a file.
  const auto r =
      run_dul({"train", test::source_path("configs/base.yaml"), "run.output_dir=" + d.file("file") + "/runs"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_FALSE(has_text(r.err, "internal error")) << r.err;
}

}  // namespace
}  // namespace dul
