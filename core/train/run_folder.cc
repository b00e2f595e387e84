#include "core/train/run_folder.h"

#include <unistd.h>

#include <torch/cuda.h>
#include <torch/torch.h>
#include <torch/version.h>

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

#include <opencv2/core/version.hpp>

#include "core/config/yaml_io.h"
#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/runtime/log.h"
#include "core/train/checkpoint.h"
#include "core/train/distributed.h"
#include "core/version.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

std::string read_all(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string timestamp() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

// The newest complete checkpoint of a run folder, or "".
std::string last_checkpoint(const fs::path& run) {
  const auto all = list_checkpoints((run / "checkpoints").string());
  return all.empty() ? std::string() : all.back();
}

// The seed a config names (`run.seed`, or a top-level `seed` as the stand-ins write theirs), or
// nothing when it names none or is not YAML.
std::optional<std::string> seed_of(const std::string& config_text, const std::string& source) {
  try {
    const ConfigNode n = parse_yaml(config_text, source);
    const ConfigNode* run = n.is_map() ? n.find("run") : nullptr;
    const ConfigNode* seed = run && run->is_map() ? run->find("seed") : n.is_map() ? n.find("seed") : nullptr;
    if (seed && seed->is_scalar()) return seed->text();
  } catch (const Error&) {
  }
  return std::nullopt;
}

// Another seed is another run, never the continuation of this one: `dul demo run.seed=1` in the
// folder of a finished seed-0 demo must train, not evaluate seed 0's model again. Other changes
// (more epochs, say) still resume, with the warning of write_files.
bool other_seed(const fs::path& run, const std::optional<std::string>& now) {
  const fs::path saved = run / "config.yaml";
  if (!now || !fs::exists(saved)) return false;
  const std::optional<std::string> was = seed_of(read_all(saved), saved.string());
  if (!was || *was == *now) return false;
  spdlog::info("resume auto: {} is a run of seed {}, this one has seed {}: not resumed", run.string(), *was, *now);
  return true;
}

// Where to resume from and in which folder, on rank 0.
RunFolder choose(const RunFolderRequest& r) {
  RunFolder f;
  const fs::path base(r.base);
  if (!r.resume.empty() && r.resume != "auto") {
    fs::path p(r.resume);
    if (fs::exists(p / "state.json")) {
      f.resume_from = p.string();
      f.dir = p.parent_path().parent_path().string();
    } else if (fs::is_directory(p / "checkpoints")) {
      f.resume_from = last_checkpoint(p);
      if (f.resume_from.empty()) throw Error(p.string() + ": this run has no complete checkpoint to resume from");
      f.dir = p.string();
    } else {
      throw Error(p.string() + ": neither a run folder nor a checkpoint folder");
    }
  } else if (r.fixed) {
    f.dir = base.string();
    if (r.resume == "auto" && fs::is_directory(base)) f.resume_from = last_checkpoint(base);
  } else if (r.resume == "auto" && fs::is_directory(base)) {
    std::vector<fs::path> runs;
    for (const auto& e : fs::directory_iterator(base))
      if (e.is_directory()) runs.push_back(e.path());
    std::sort(runs.rbegin(), runs.rend());  // newest timestamp first
    const std::optional<std::string> seed = seed_of(r.config_yaml, "the run's config");
    for (const auto& run : runs) {
      if (other_seed(run, seed)) continue;
      f.resume_from = last_checkpoint(run);
      if (!f.resume_from.empty()) {
        f.dir = run.string();
        break;
      }
    }
    if (f.resume_from.empty()) spdlog::info("resume auto: no checkpoint under {} yet; starting afresh", base.string());
  }
  if (f.dir.empty()) {
    const std::string name = timestamp();
    fs::path dir = base / name;
    for (int k = 1; fs::exists(dir); ++k) dir = base / (name + "-" + std::to_string(k));
    f.dir = dir.string();
  }
  return f;
}

void write_files(const RunFolderRequest& r, const RunFolder& f, const Distributed& dist, const c10::Device& device) {
  const fs::path cfg_file = fs::path(f.dir) / "config.yaml";
  if (!fs::exists(cfg_file)) {
    write_file_atomic(cfg_file.string(), r.config_yaml);
  } else if (read_all(cfg_file) != r.config_yaml) {
    spdlog::warn("resuming with a config that differs from {}; the new one is saved beside it", cfg_file.string());
    write_file_atomic((fs::path(f.dir) / ("config.resume-" + timestamp() + ".yaml")).string(), r.config_yaml);
  }
  std::ofstream(fs::path(f.dir) / "command.txt", std::ios::app) << r.command_line << "\n";
  nlohmann::json env{{"dul_version", kDulVersion},
                     {"git_revision", kGitRevision},
                     {"libtorch", TORCH_VERSION},
                     {"opencv", CV_VERSION},
                     {"threads", at::get_num_threads()},
                     {"device", device.str()},
                     {"cuda_available", torch::cuda::is_available()},
                     {"world_size", dist.world()},
                     {"command", r.command_line}};
  env.update(r.environment);
  char host[256] = "";
  ::gethostname(host, sizeof host - 1);
  env["host"] = host;
  write_file_atomic((fs::path(f.dir) / "environment.json").string(), env.dump(2) + "\n");
}

}  // namespace

RunFolder open_run_folder(const RunFolderRequest& r, Distributed& dist, const c10::Device& device) {
  RunFolder f;
  std::string failed;
  if (dist.is_main()) {
    try {
      f = choose(r);
      f.lock = FolderLock::acquire(f.dir, "dul train");
      // Chosen again under the lock: a writer that held it until now may have checkpointed since.
      const RunFolder again = choose(r);
      if (again.dir == f.dir) f.resume_from = again.resume_from;
    } catch (const Error& e) {
      failed = e.what();
    }
  }
  // A refusal on rank 0 stops every rank now, not at the collective timeout.
  failed = dist.share("run_dir_error", failed);
  if (!failed.empty()) throw Error(failed);
  // Every rank uses rank 0's choice (clocks and folder listings could differ).
  f.dir = dist.share("run_dir", f.dir);
  f.resume_from = dist.share("resume_from", f.resume_from);
  fs::create_directories(fs::path(f.dir) / "checkpoints");
  if (dist.is_main()) write_files(r, f, dist, device);
  return f;
}

}  // namespace dul
