// A training run's folder: <base>/<timestamp>/ (or `base` itself for a fixed folder) with
// config.yaml (resolved), command.txt, environment.json (versions, threads, device, world size,
// git revision and what the caller adds) and checkpoints/. Resume finds its checkpoint here:
// "auto" continues the newest run under `base` from its last complete checkpoint; a path takes a
// run folder or a checkpoint folder.
#pragma once

#include <string>

#include <c10/core/Device.h>
#include <nlohmann/json.hpp>

#include "core/io/folder_lock.h"

namespace dul {

class Distributed;

struct RunFolderRequest {
  std::string base;          // <output_dir>/<name>
  bool fixed = false;        // base is the run folder (resumed with "auto" when it has a checkpoint)
  std::string resume;        // "", "auto", or a path
  std::string config_yaml;   // the resolved config, saved as config.yaml
  std::string command_line;  // appended to command.txt
  nlohmann::json environment = nlohmann::json::object();  // joins environment.json
};

struct RunFolder {
  std::string dir;
  std::string resume_from;  // a checkpoint folder, or empty: a fresh start
  FolderLock lock;          // rank 0's, for the run's lifetime: a second `dul train` on it fails at once
};

// Every rank gets rank 0's choice. Only rank 0 writes the files.
RunFolder open_run_folder(const RunFolderRequest& r, Distributed& dist, const c10::Device& device);

}  // namespace dul
