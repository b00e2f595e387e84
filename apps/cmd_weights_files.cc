// dul weights inspect FILE     every tensor's name, dtype and shape, and the parameter count
// dul weights diff A B         keys missing on either side, shape or dtype mismatches
// Torch-free (the safetensors header is all they read): dul-lite runs them.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apps/cmd_weights_files.h"
#include "core/io/safetensors.h"

namespace dul::apps {
namespace {

std::string shape_of(const TensorInfo& t) {
  std::string s = "[";
  for (size_t i = 0; i < t.shape.size(); ++i) s += (i ? ", " : "") + std::to_string(t.shape[i]);
  return s + "]";
}

std::string human_count(int64_t n) {
  if (n >= 1000000000) return fmt::format("{:.2f}B", n / 1e9);
  if (n >= 1000000) return fmt::format("{:.2f}M", n / 1e6);
  if (n >= 1000) return fmt::format("{:.1f}K", n / 1e3);
  return std::to_string(n);
}

int inspect(const std::string& path, bool show_metadata) {
  SafetensorsFile f = SafetensorsFile::open(path);  // mapped: the header is all it reads
  size_t wn = 4, wd = 5;
  for (const auto& t : f.tensors()) {
    wn = std::max(wn, t.name.size());
    wd = std::max(wd, std::string(dtype_name(t.dtype)).size());
  }
  for (const auto& t : f.tensors())
    fmt::print("{:<{}}  {:<{}}  {}\n", t.name, wn, dtype_name(t.dtype), wd, shape_of(t));
  uint64_t bytes = 0;
  for (const auto& t : f.tensors()) bytes += t.nbytes();
  fmt::print("{} tensors, {} parameters ({}), {:.1f} MiB of data\n", f.tensors().size(), f.total_numel(),
             human_count(f.total_numel()), bytes / 1048576.0);
  if (show_metadata)
    for (const auto& [k, v] : f.metadata()) fmt::print("metadata {} = {}\n", k, v);
  return 0;
}

int diff(const std::string& a_path, const std::string& b_path) {
  SafetensorsFile a = SafetensorsFile::open(a_path);
  SafetensorsFile b = SafetensorsFile::open(b_path);
  int only_a = 0, only_b = 0, mismatched = 0;
  for (const auto& t : a.tensors()) {
    const TensorInfo* u = b.find(t.name);
    if (!u) {
      fmt::print("only in A: {}  {} {}\n", t.name, dtype_name(t.dtype), shape_of(t));
      ++only_a;
    } else if (u->shape != t.shape || u->dtype != t.dtype) {
      fmt::print("mismatch:  {}  A {} {}  B {} {}\n", t.name, dtype_name(t.dtype), shape_of(t), dtype_name(u->dtype),
                 shape_of(*u));
      ++mismatched;
    }
  }
  for (const auto& u : b.tensors()) {
    if (!a.find(u.name)) {
      fmt::print("only in B: {}  {} {}\n", u.name, dtype_name(u.dtype), shape_of(u));
      ++only_b;
    }
  }
  fmt::print("A: {} ({} tensors), B: {} ({} tensors): {} only in A, {} only in B, {} mismatched\n", a_path,
             a.tensors().size(), b_path, b.tensors().size(), only_a, only_b, mismatched);
  return only_a + only_b + mismatched == 0 ? 0 : 1;
}

}  // namespace

Runner setup_weights_files(CLI::App& sub) {
  sub.require_subcommand(1, 1);
  auto file = std::make_shared<std::string>();
  auto metadata = std::make_shared<bool>(false);
  auto a = std::make_shared<std::string>();
  auto b = std::make_shared<std::string>();
  CLI::App* ins = sub.add_subcommand("inspect", "list every tensor (name, dtype, shape) and the parameter count");
  ins->add_option("file", *file, "safetensors file")->required();
  ins->add_flag("--metadata", *metadata, "also print the __metadata__ entries");
  CLI::App* dif =
      sub.add_subcommand("diff", "compare the keys, shapes and dtypes of two files (exit 1 if they differ)");
  dif->add_option("a", *a, "first safetensors file")->required();
  dif->add_option("b", *b, "second safetensors file")->required();
  return [=] {
    if (ins->parsed()) return inspect(*file, *metadata);
    if (dif->parsed()) return diff(*a, *b);
    return 2;
  };
}

const CommandSetup kWeightsFilesSetup("weights", setup_weights_files, Reach::LiteToo);

}  // namespace dul::apps
