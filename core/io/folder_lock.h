// One writer per output folder: a run folder, a priors or prompts --out, a descriptors --out.
// The lock is flock(2) on <dir>/.dul.lock, so it is released when the holder exits or dies (a
// lock is never stale, nothing to clean up); the file names the holder (pid, host, command,
// start) for the error a second writer gets at once. Within one process a folder locked twice
// (the demo's stages) shares the lock.
#pragma once

#include <memory>
#include <string>

namespace dul {

class FolderLock {
 public:
  // Creates `dir` if needed and takes its lock, or throws Error "<dir>: in use by ..." naming
  // the holder. `what` says which command holds it ("dul priors"). Shards of one --out (a Slurm
  // array writes them at once, to disjoint files) each lock their own: lock_name_for_shard.
  static FolderLock acquire(const std::string& dir, const std::string& what,
                            const std::string& lock_name = ".dul.lock");
  FolderLock() = default;
  bool held() const { return static_cast<bool>(impl_); }

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

// ".dul.lock" for a whole run (shards == 1), ".dul.shard-I-of-N.lock" for shard I of N.
std::string lock_name_for_shard(int shard, int shards);

// Removes `.<name>.tmp-*` files that atomic writes of a killed run left under `dir`
// (recursively), those at least `min_age_s` old. Call it with the folder's lock held: with the
// whole folder's lock (0 s) none is a live writer's; beside other shards, 3600 s (no atomic
// write lasts an hour). Returns how many it removed.
int64_t remove_stale_temporaries(const std::string& dir, double min_age_s = 0);

}  // namespace dul
