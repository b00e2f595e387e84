#include "core/train/checkpoint.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>
#include <cerrno>
#include <cstdlib>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <torch/torch.h>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/io/bounded_read.h"
#include "core/io/safetensors.h"
#include "core/io/tensor_checksums.h"
#include "core/runtime/log.h"

namespace fs = std::filesystem;

namespace dul {

namespace {

void fsync_dir(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

const char* const kTensorFiles[] = {"model.safetensors", "optimizer.safetensors"};

nlohmann::json parse_state(const fs::path& file) {
  const std::string text = read_bounded_text(file.string(), kMaxSidecarBytes, "checkpoint state");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw FormatError(file.string() + ": bad JSON: " + e.what());
  }
  return j;
}

}  // namespace

int64_t checkpoint_step(const nlohmann::json& state, const std::string& file) {
  if (!state.is_object()) throw FormatError(file + ": not a JSON object");
  const auto train = state.find("train");
  if (train == state.end() || !train->is_object())
    throw FormatError(file + ": key 'train' is missing or not an object");
  for (const char* k : {"step", "epoch", "batch_in_epoch", "samples", "skipped_steps"}) {
    const auto v = train->find(k);
    if (v == train->end()) {
      if (std::string(k) == "step") throw FormatError(file + ": key 'train.step' is missing");
      continue;
    }
    if (!v->is_number_integer() || v->get<int64_t>() < 0)
      throw FormatError(file + ": key 'train." + k + "' is " + v->dump() + ", not a non-negative integer");
  }
  return train->at("step").get<int64_t>();
}

void verify_checkpoint_file(const std::string& dir, const std::string& file, const nlohmann::json& state) {
  const std::string path = (fs::path(dir) / file).string();
  const auto files = state.find("files");
  if (files == state.end()) {
    spdlog::warn("{}: written before checkpoints recorded their tensors' checksums; loaded unverified", path);
    return;
  }
  const auto want = files->find(file);
  if (!files->is_object() || want == files->end() || !want->is_object())
    throw FormatError((fs::path(dir) / "state.json").string() + ": key 'files." + file +
                      "' is missing or not an object");
  verify_safetensors_checksums(path, *want);
}

std::string write_checkpoint(const std::string& checkpoints_dir, const std::string& name, const CheckpointContents& c) {
  const fs::path root(checkpoints_dir), final_dir = root / name;
  fs::create_directories(root);
  const fs::path tmp = root / fmt::format(".{}.tmp-{}", name, ::getpid());
  try {
    fs::remove_all(tmp);
    fs::create_directories(tmp);
    save_safetensors((tmp / "model.safetensors").string(), c.model, {{"producer", "dul"}});
    save_safetensors((tmp / "optimizer.safetensors").string(), c.optimizer, {{"producer", "dul"}});
    // The checksums of the bytes as written (read back from the page cache), so a load finds
    // a missing, swapped or flipped tensor.
    nlohmann::json state = c.state;
    for (const char* f : kTensorFiles)
      state["files"][f] = safetensors_checksums(SafetensorsFile::open((tmp / f).string()));
    write_file_atomic((tmp / "state.json").string(), state.dump(2) + "\n");  // last: marks it complete
    fsync_dir(tmp);
  } catch (const std::exception& e) {
    // A full disk must not keep the partial copy: it would hold the space the next save needs.
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    throw Error(fmt::format("checkpoint {}: could not be written ({}); the earlier checkpoints are kept",
                            final_dir.string(), e.what()));
  }
  std::error_code ec;
  fs::remove_all(final_dir, ec);
  fs::rename(tmp, final_dir);
  fsync_dir(root);
  return final_dir.string();
}

nlohmann::json read_checkpoint_state(const std::string& dir) {
  const fs::path d(dir);
  if (!fs::exists(d / "state.json")) throw FormatError(dir + ": not a complete checkpoint (no state.json)");
  nlohmann::json state = parse_state(d / "state.json");
  checkpoint_step(state, (d / "state.json").string());
  return state;
}

CheckpointContents read_checkpoint(const std::string& dir) {
  const fs::path d(dir);
  CheckpointContents c;
  c.state = read_checkpoint_state(dir);
  for (const char* f : kTensorFiles) verify_checkpoint_file(dir, f, c.state);
  c.model = load_safetensors((d / "model.safetensors").string());
  c.optimizer = load_safetensors((d / "optimizer.safetensors").string());
  for (const auto& [n, t] : c.model)
    if (t.is_floating_point() && !torch::isfinite(t).all().item<bool>())
      throw FormatError((d / "model.safetensors").string() + ": tensor '" + n + "' holds NaN or Inf");
  return c;
}

std::vector<std::string> list_checkpoints(const std::string& checkpoints_dir) {
  std::vector<std::pair<int64_t, std::string>> found;
  if (!fs::is_directory(checkpoints_dir)) return {};
  for (const auto& e : fs::directory_iterator(checkpoints_dir)) {
    const std::string n = e.path().filename().string();
    if (!e.is_directory() || n.empty() || n[0] == '.' || !fs::exists(e.path() / "state.json")) continue;
    if (n.find("-rank") != std::string::npos) continue;  // other ranks' copies (checkpoint every_rank)
    try {
      found.emplace_back(checkpoint_step(parse_state(e.path() / "state.json"), (e.path() / "state.json").string()),
                         e.path().string());
    } catch (const FormatError& err) {
      // Resume and eval fall back to the one before: never without saying why.
      spdlog::warn("checkpoint {} is skipped: {}", e.path().string(), err.what());
    }
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& [s, p] : found) out.push_back(p);
  return out;
}

void prune_checkpoints(const std::string& checkpoints_dir, int keep_last, const std::vector<std::string>& keep) {
  const auto all = list_checkpoints(checkpoints_dir);
  for (size_t i = 0; i + static_cast<size_t>(std::max(0, keep_last)) < all.size(); ++i) {
    const std::string name = fs::path(all[i]).filename().string();
    if (std::find(keep.begin(), keep.end(), name) != keep.end()) continue;
    fs::remove_all(all[i]);
  }
  // Leftovers of interrupted writes: temporaries of processes that are gone. Another live
  // process's (a second rank writing its copy at this moment) is left alone.
  for (const auto& e : fs::directory_iterator(checkpoints_dir)) {
    const std::string n = e.path().filename().string();
    const size_t at = n.rfind(".tmp-");
    if (n.empty() || n[0] != '.' || at == std::string::npos) continue;
    const pid_t writer = static_cast<pid_t>(std::atol(n.c_str() + at + 5));
    const bool alive = writer > 0 && writer != ::getpid() && (::kill(writer, 0) == 0 || errno == EPERM);
    if (!alive) fs::remove_all(e.path());
  }
}

}  // namespace dul
