#include "core/io/folder_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>

#include "core/error.h"
#include "core/runtime/log.h"

namespace fs = std::filesystem;

namespace dul {

struct FolderLock::Impl {
  int fd = -1;
  pid_t pid = 0;  // a forked child inherits the map below but not the right to share the lock
  ~Impl() {
    if (fd >= 0) ::close(fd);  // releases the flock
  }
};

namespace {

std::mutex g_mu;
std::map<std::string, std::weak_ptr<FolderLock::Impl>> g_held;  // this process's locks by folder

std::string holder_line(const std::string& what) {
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  char when[32] = {};
  const std::time_t t = std::time(nullptr);
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S", std::localtime(&t));
  return "pid " + std::to_string(::getpid()) + " on " + host + " (" + what + ", since " + when + ")\n";
}

}  // namespace

std::string lock_name_for_shard(int shard, int shards) {
  return shards <= 1 ? std::string(".dul.lock")
                     : ".dul.shard-" + std::to_string(shard) + "-of-" + std::to_string(shards) + ".lock";
}

FolderLock FolderLock::acquire(const std::string& dir, const std::string& what, const std::string& lock_name) {
  fs::create_directories(dir);
  const std::string key = (fs::weakly_canonical(dir) / lock_name).string();
  std::lock_guard<std::mutex> lock(g_mu);
  FolderLock out;
  if (auto held = g_held[key].lock(); held && held->pid == ::getpid()) {
    out.impl_ = held;
    return out;
  }
  const std::string path = (fs::path(dir) / lock_name).string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(path + ": cannot create the folder's lock: " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    if (err == ENOSYS || err == EOPNOTSUPP || err == ENOLCK) {
      // A file system without flock (NFS mounted nolock, Lustre without -o flock): unguarded.
      spdlog::warn("{}: this file system cannot lock files ({}); one writer per folder is not enforced here", dir,
                   std::strerror(err));
      ::close(fd);
      return out;
    }
    std::string holder;
    std::getline(std::ifstream(path), holder);
    ::close(fd);
    if (err == EWOULDBLOCK)
      throw Error(dir + ": in use by " + (holder.empty() ? std::string("another process") : holder) +
                  "; one writer per folder: wait for it or give another folder");
    throw Error(path + ": cannot lock: " + std::strerror(err));
  }
  const std::string line = holder_line(what);
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, line.data(), line.size(), 0) < 0) {
    // The lock holds without its note; the holder is then "another process".
  }
  // Released under the mutex, so that another thread of this process never sees the entry gone
  // while the descriptor (and so the lock) still lives.
  out.impl_ = std::shared_ptr<Impl>(new Impl, [](Impl* p) {
    std::lock_guard<std::mutex> l(g_mu);
    delete p;
  });
  out.impl_->fd = fd;
  out.impl_->pid = ::getpid();
  g_held[key] = out.impl_;
  return out;
}

int64_t remove_stale_temporaries(const std::string& dir, double min_age_s) {
  int64_t n = 0;
  const auto now = fs::file_time_type::clock::now();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  for (auto it = fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code entry;  // one entry's trouble skips that entry, not the rest of the walk
    if (name.size() > 1 && name[0] == '.' && name.find(".tmp-") != std::string::npos && it->is_regular_file(entry)) {
      const auto written = fs::last_write_time(it->path(), entry);
      if (entry || std::chrono::duration<double>(now - written).count() < min_age_s) continue;
      if (fs::remove(it->path(), entry)) ++n;
    }
  }
  return n;
}

}  // namespace dul
