// Loading a 256 MiB safetensors file into torch tensors, against the baseline of reading the
// same bytes with read(2) into one buffer (the floor for any loader that copies). The loader
// maps the file (MAP_POPULATE) and views it, so it can beat that floor; "load + one pass" adds
// the sum over every tensor, which a copying loader's fresh pages would pay for on first touch.
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <vector>

#include <fmt/format.h>
#include <torch/torch.h>

#include "bench/bench_util.h"
#include "core/io/tensor_io.h"

int main() {
  using namespace dul;
  bench::setup_threads();
  const std::string path = (std::filesystem::temp_directory_path() / "dul_bench.safetensors").string();
  NamedTensors t;
  for (int i = 0; i < 64; ++i) t.emplace_back(fmt::format("layer{}.weight", i), torch::randn({1024, 1024}));
  save_safetensors(path, t);
  const size_t size = std::filesystem::file_size(path);
  std::vector<char> buf(size);

  auto raw = bench::measure([&] {
    int fd = ::open(path.c_str(), O_RDONLY);
    size_t off = 0;
    while (off < size) {
      ssize_t n = ::read(fd, buf.data() + off, size - off);
      if (n <= 0) break;
      off += static_cast<size_t>(n);
    }
    ::close(fd);
  });
  auto load = bench::measure([&] { auto x = load_safetensors(path); });
  auto load_pass = bench::measure([&] {
    auto x = load_safetensors(path);
    double sum = 0;
    for (const auto& [n, v] : x) sum += v.sum().item<double>();
    if (sum == 1.2345) std::puts("");  // keeps the pass
  });
  auto save = bench::measure([&] { save_safetensors(path + ".w", t); }, 1.0, 2);
  fmt::print("file: {:.0f} MiB, {} tensors\n", size / 1048576.0, t.size());
  bench::report("read(2) into one buffer", raw);
  bench::report("load_safetensors (mmap, validate, view)", load, &raw,
                fmt::format("{:.2f} GB/s", size / load.median_s / 1e9));
  bench::report("load_safetensors + one pass over the data", load_pass, &raw,
                fmt::format("{:.2f} GB/s", size / load_pass.median_s / 1e9));
  bench::report("save_safetensors (atomic, fsync)", save, &raw, fmt::format("{:.2f} GB/s", size / save.median_s / 1e9));
  std::remove(path.c_str());
  std::remove((path + ".w").c_str());
  return 0;
}
