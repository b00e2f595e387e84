#include "geometry/colmap_runner.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>

#include <unistd.h>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/runtime/log.h"
#include "core/runtime/parallel.h"
#include "core/runtime/stopwatch.h"
#include "core/runtime/subprocess.h"
#include "geometry/sift_matching.h"

namespace fs = std::filesystem;

namespace dul {

bool colmap_has_cuda(const std::string& exe) {
  static std::map<std::string, bool> cache;
  static std::mutex mu;
  std::lock_guard<std::mutex> lock(mu);
  if (cache.count(exe)) return cache[exe];
  const std::string log =
      (fs::temp_directory_path() / ("dul-colmap-help-" + std::to_string(::getpid()) + ".txt")).string();
  bool cuda = false;
  try {
    run_subprocess({exe, "-h"}, {{"QT_QPA_PLATFORM", "offscreen"}}, log, 30);
    std::ifstream in(log);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    cuda = text.find("with CUDA") != std::string::npos && text.find("without CUDA") == std::string::npos;
  } catch (const Error&) {
  }
  fs::remove(log);
  return cache[exe] = cuda;
}

namespace {

// COLMAP's --*.num_threads: the option's, or every core.
int thread_number(const ColmapOptions& o) { return resolve_jobs(o.threads); }
std::string thread_count(const ColmapOptions& o) { return std::to_string(thread_number(o)); }

// Why a COLMAP step failed, or "" when it did not.
std::string step_failure(const std::string& name, const SubprocessResult& r, const std::string& log, double timeout_s) {
  if (r.timed_out)
    return "colmap " + name + " timed out after " + std::to_string(static_cast<int>(timeout_s)) + " s (log: " + log +
           ")";
  if (r.exit_code != 0)
    return "colmap " + name + " failed with exit code " + std::to_string(r.exit_code) + " (log: " + log + ")";
  return "";
}

// Whether COLMAP's raw match list can name the views: it reads "NAME1 NAME2" split at blanks.
bool names_without_blanks(const std::vector<std::string>& images) {
  return std::none_of(images.begin(), images.end(), [](const std::string& img) {
    const std::string name = fs::path(img).filename().string();
    return std::any_of(name.begin(), name.end(), [](unsigned char c) { return std::isspace(c) != 0; });
  });
}

// The pairs split into at most `parts` lists of about equal matches (RANSAC's work), for COLMAP's
// verification on that many cores; no more lists than one per kPairsPerImporter pairs, as each
// importer is a process that loads the database (about 0.1 s).
constexpr size_t kPairsPerImporter = 8;
std::vector<std::vector<PairMatches>> split_by_matches(std::vector<PairMatches> pairs, size_t parts) {
  std::sort(pairs.begin(), pairs.end(),
            [](const PairMatches& a, const PairMatches& b) { return a.matches.size() > b.matches.size(); });
  std::vector<std::vector<PairMatches>> out(std::max<size_t>(1, std::min(parts, pairs.size() / kPairsPerImporter)));
  std::vector<size_t> load(out.size(), 0);
  for (auto& p : pairs) {
    const size_t k = std::min_element(load.begin(), load.end()) - load.begin();
    load[k] += p.matches.size();
    out[k].push_back(std::move(p));
  }
  return out;
}

// dul's matching: every pair of the features COLMAP extracted, matched in LibTorch, then
// verified by COLMAP: its matches_importer verifies a list on one thread, so each of `threads`
// importers verifies a share of the pairs in a copy of the database, merged back after. "" when
// done, else why not; the database is then as the extractor left it.
template <class Steps>
std::string match_with_libtorch(const fs::path& work, int threads, Steps& steps, ColmapResult& res) {
  const std::string db = (work / "database.db").string(), features = (work / "features.db").string();
  std::vector<std::string> copies;  // the importers' databases, when there are several
  bool saved = false;               // features.db holds the extractor's database
  // Whatever happens, the copies go, and a failure leaves the extractor's database.
  auto finish = [&](std::string error) {
    try {
      if (!error.empty() && saved) fs::copy_file(features, db, fs::copy_options::overwrite_existing);
    } catch (const std::exception& e) {
      error += "; restoring the database failed: " + std::string(e.what());
    }
    std::error_code ignored;
    fs::remove(features, ignored);
    for (const auto& c : copies) fs::remove(c, ignored);
    return error;
  };
  const auto t0 = SteadyClock::now();
  size_t listed = 0;
  std::vector<std::vector<std::string>> importers;
  try {
    const auto parts = split_by_matches(match_every_pair(read_descriptors(db)), static_cast<size_t>(threads));
    fs::copy_file(db, features, fs::copy_options::overwrite_existing);  // to restore if the import fails
    saved = true;
    for (size_t k = 0; k < parts.size(); ++k) {
      const std::string n = parts.size() > 1 ? "-" + std::to_string(k + 1) : "";
      const std::string list = (work / ("raw_matches" + n + ".txt")).string();
      std::string target = db;
      if (parts.size() > 1) {
        target = (work / ("verify" + n + ".db")).string();
        copies.push_back(target);
        fs::copy_file(db, target, fs::copy_options::overwrite_existing);
      }
      write_match_list(list, parts[k]);
      // Raw matches are verified, not matched: no GPU, one thread each.
      importers.push_back({"--database_path", target, "--match_list_path", list, "--match_type", "raw",
                           "--SiftMatching.use_gpu", "0", "--SiftMatching.num_threads", "1"});
      listed += parts[k].size();
    }
  } catch (const std::exception& e) {
    return finish(e.what());
  }
  res.step_seconds["matching"] += seconds_since(t0);
  std::string error = steps("matches_importer", importers, "verification");
  // COLMAP's importer skips a pair it cannot read and still exits 0: every pair must be there.
  if (error.empty()) try {
      if (!copies.empty()) merge_verified_parts(db, copies);
      if (const size_t n = count_two_view_geometries(db); n != listed)
        error = "colmap matches_importer verified " + std::to_string(n) + " of the " + std::to_string(listed) +
                " pairs listed in " + (work / "raw_matches*.txt").string();
    } catch (const FormatError& e) {
      error = e.what();
    }
  return finish(error);
}

// The matching step: dul's (matching: libtorch, exhaustive), falling back to COLMAP's own
// matcher when it cannot be done, or COLMAP's own matcher.
template <class Step, class Steps>
std::string match(const std::vector<std::string>& images, const fs::path& work, const ColmapOptions& o, Step& step,
                  Steps& steps, ColmapResult& res) {
  const std::string gpu = colmap_has_cuda(o.executable) ? "1" : "0";
  const std::string threads = thread_count(o);
  if (o.matching == DescriptorMatching::Libtorch && o.matcher == Matcher::Exhaustive) {
    const std::string why = names_without_blanks(images)
                                ? match_with_libtorch(work, thread_number(o), steps, res)
                                : "a view's file name holds a blank, which COLMAP's match list cannot name";
    if (why.empty()) {
      res.matching = "libtorch";
      return "";
    }
    spdlog::warn("colmap: dul's matching failed ({}); COLMAP's exhaustive matcher matches instead", why);
  }
  res.matching = "colmap";
  const std::string matcher = o.matcher == Matcher::Exhaustive ? "exhaustive_matcher" : "sequential_matcher";
  return step(matcher,
              {"--database_path", (work / "database.db").string(), "--SiftMatching.use_gpu", gpu,
               "--SiftMatching.num_threads", threads},
              "matching");
}

}  // namespace

ColmapResult run_colmap(const std::vector<std::string>& images, const std::string& work_dir, const ColmapOptions& o) {
  ColmapResult res;
  const auto t0 = SteadyClock::now();
  auto done = [&](const std::string& reason) {
    res.reason = reason;
    res.ok = reason.empty();
    res.seconds = seconds_since(t0);
    return res;
  };
  if (find_executable(o.executable).empty()) return done("colmap executable '" + o.executable + "' not found on PATH");
  if (images.size() < 2)
    return done("only " + std::to_string(images.size()) + " image(s): nothing to reconstruct from");
  const fs::path work(work_dir);
  fs::create_directories(work / "logs");
  const fs::path image_dir = fs::path(images.front()).parent_path();
  std::string list;
  for (const auto& img : images) {
    if (fs::path(img).parent_path() != image_dir)
      throw Error("run_colmap: the images of one place must share a folder (" + img + ")");
    list += fs::path(img).filename().string() + "\n";
  }
  write_file_atomic((work / "image_list.txt").string(), list);
  // A fresh database and model each run: COLMAP would otherwise mix in an earlier attempt.
  fs::remove(work / "database.db");
  fs::remove_all(work / "sparse");
  fs::create_directories(work / "sparse");

  const bool cuda = colmap_has_cuda(o.executable);
  const std::string gpu = cuda ? "1" : "0";
  const std::string threads = thread_count(o);
  const std::map<std::string, std::string> env = {{"QT_QPA_PLATFORM", "offscreen"}};
  // Runs `colmap NAME ARGS`; its time adds to step_seconds[part].
  auto step = [&](const std::string& name, std::vector<std::string> args, const std::string& part) -> std::string {
    args.insert(args.begin(), {o.executable, name});
    const std::string log = (work / "logs" / (name + ".log")).string();
    const SubprocessResult r = run_subprocess(args, env, log, o.timeout_s);
    res.step_seconds[part] += r.seconds;
    spdlog::debug("colmap {}: exit {} in {:.1f} s", name, r.exit_code, r.seconds);
    return step_failure(name, r, log, o.timeout_s);
  };
  // Runs `colmap NAME ARGS` once for each ARGS, all at once; their wall time adds to
  // step_seconds[part]. The first failure is reported.
  auto steps = [&](const std::string& name, const std::vector<std::vector<std::string>>& each,
                   const std::string& part) -> std::string {
    if (each.size() == 1) return step(name, each.front(), part);
    const auto t_steps = SteadyClock::now();
    std::vector<SubprocessResult> runs(each.size());
    std::vector<std::string> logs(each.size());
    std::vector<std::string> failures(each.size());
    for (size_t k = 0; k < each.size(); ++k)
      logs[k] = (work / "logs" / (name + "-" + std::to_string(k + 1) + ".log")).string();
    parallel_for(static_cast<int64_t>(each.size()), static_cast<int>(each.size()), [&](int64_t k) {
      std::vector<std::string> args = each[k];
      args.insert(args.begin(), {o.executable, name});
      try {
        runs[k] = run_subprocess(args, env, logs[k], o.timeout_s);
      } catch (const std::exception& e) {  // every importer runs; the first failure is reported
        failures[k] = e.what();
      }
    });
    res.step_seconds[part] += seconds_since(t_steps);
    for (size_t k = 0; k < each.size(); ++k) {
      spdlog::debug("colmap {} ({} of {}): exit {} in {:.1f} s", name, k + 1, each.size(), runs[k].exit_code,
                    runs[k].seconds);
      if (!failures[k].empty()) return failures[k];
      if (auto e = step_failure(name, runs[k], logs[k], o.timeout_s); !e.empty()) return e;
    }
    return "";
  };
  const std::string db = (work / "database.db").string();
  if (auto e = step(
          "feature_extractor",
          {"--database_path", db, "--image_path", image_dir.string(), "--image_list_path",
           (work / "image_list.txt").string(), "--ImageReader.camera_model", o.camera_model,
           "--ImageReader.single_camera", o.single_camera ? "1" : "0", "--SiftExtraction.use_gpu", gpu,
           "--SiftExtraction.max_image_size", std::to_string(o.max_image_size), "--SiftExtraction.max_num_features",
           std::to_string(o.max_num_features), "--SiftExtraction.num_threads", threads},
          "features");
      !e.empty())
    return done(e);
  if (auto e = match(images, work, o, step, steps, res); !e.empty()) return done(e);
  // The views that verified matches join: the mapper can register no more than the largest
  // group, so the retries aim at that group, and a folder of several places says so.
  size_t reachable = images.size();
  try {
    std::vector<std::string> names;
    names.reserve(images.size());
    for (const auto& img : images) names.push_back(fs::path(img).filename().string());
    res.scene_groups = scene_groups(names, read_verified_pairs(db), o.min_pair_inliers);
    reachable = res.scene_groups.front().size();
  } catch (const FormatError& e) {
    spdlog::warn("colmap: the view groups are unknown ({}); the mapper aims at every view", e.what());
  }
  if (res.scene_groups.size() > 1) {
    std::string sizes;
    for (const auto& g : res.scene_groups) sizes += (sizes.empty() ? "" : ", ") + std::to_string(g.size());
    spdlog::warn(
        "colmap: the {} views split into {} groups that share no verified matches (sizes {}): only the largest "
        "can be reconstructed; the others show other places or overlap it too little",
        images.size(), res.scene_groups.size(), sizes);
  }
  if (static_cast<int>(reachable) < o.min_registered)
    return done("no " + std::to_string(o.min_registered) + " of the " + std::to_string(images.size()) +
                " views share verified matches (the largest group has " + std::to_string(reachable) + ")");
  // Each mapper attempt writes into sparse-attempt/; a model better than the best so far moves
  // to sparse/0, so the folder ends with the one model used. COLMAP discards a model of fewer
  // than Mapper.min_model_size (10) views and then fails, so a place of 10 views with one
  // unregistered failed at random; our own min_registered decides.
  const int complete =
      std::max(o.min_registered, static_cast<int>(std::ceil(o.complete_fraction * static_cast<double>(reachable))));
  const fs::path attempt_dir = work / "sparse-attempt";
  std::string mapper_error;
  for (int attempt = 0; attempt < o.mapper_attempts && res.registered < complete; ++attempt) {
    const int seed = o.random_seed + attempt;
    fs::remove_all(attempt_dir);
    fs::create_directories(attempt_dir);
    ++res.mapper_runs;
    mapper_error =
        step("mapper",
             {"--random_seed", std::to_string(seed), "--database_path", db, "--image_path", image_dir.string(),
              "--output_path", attempt_dir.string(), "--Mapper.num_threads", threads, "--Mapper.min_model_size",
              std::to_string(o.min_registered), "--Mapper.min_num_matches", std::to_string(o.min_pair_inliers)},
             "mapper");
    if (!mapper_error.empty()) {
      spdlog::info("{} (attempt {} of {}, seed {})", mapper_error, attempt + 1, o.mapper_attempts, seed);
      continue;
    }
    // COLMAP may split the scene into several models: the one with the most registered views.
    int best = 0;
    fs::path best_dir;
    for (const auto& e : fs::directory_iterator(attempt_dir)) {
      if (!e.is_directory()) continue;
      try {
        const int n = static_cast<int>(colmap::read_model(e.path().string()).images.size());
        if (n > best) best = n, best_dir = e.path();
      } catch (const FormatError& err) {
        spdlog::warn("colmap model {} unreadable: {}", e.path().string(), err.what());
      }
    }
    if (best < complete)
      spdlog::info("colmap mapper registered {} of {} views (attempt {} of {}, seed {})", best, images.size(),
                   attempt + 1, o.mapper_attempts, seed);
    if (best > res.registered) {
      fs::remove_all(work / "sparse");
      fs::create_directories(work / "sparse");
      fs::rename(best_dir, work / "sparse" / "0");
      res.registered = best;
      res.mapper_seed = seed;
    }
  }
  fs::remove_all(attempt_dir);
  if (res.registered == 0 && !mapper_error.empty()) return done(mapper_error);
  if (res.registered > 0) {
    res.model_dir = (work / "sparse" / "0").string();
    res.model = colmap::read_model(res.model_dir);
  }
  if (res.registered < o.min_registered)
    return done("colmap registered " + std::to_string(res.registered) + " of " + std::to_string(images.size()) +
                " views (need " + std::to_string(o.min_registered) + ")");
  if (static_cast<int>(res.model.points.size()) < o.min_points)
    return done("colmap reconstructed " + std::to_string(res.model.points.size()) + " sparse points (need " +
                std::to_string(o.min_points) + ")");

  const bool dense = o.dense == DenseMode::On || (o.dense == DenseMode::Auto && cuda);
  if (dense) {
    const std::string dense_dir = (work / "dense").string();
    if (auto e = step("image_undistorter",
                      {"--image_path", image_dir.string(), "--input_path", res.model_dir, "--output_path", dense_dir,
                       "--output_type", "COLMAP"},
                      "dense");
        !e.empty())
      spdlog::warn("{}; continuing with the sparse model", e);
    else if (auto e2 = step("patch_match_stereo",
                            {"--workspace_path", dense_dir, "--PatchMatchStereo.geom_consistency", "true"}, "dense");
             !e2.empty())
      spdlog::warn("{}; continuing with the sparse model", e2);
    else if (auto e3 = step("stereo_fusion", {"--workspace_path", dense_dir, "--output_path", dense_dir + "/fused.ply"},
                            "dense");
             !e3.empty())
      spdlog::warn("{}; continuing with the sparse model", e3);
    else
      res.fused_ply = dense_dir + "/fused.ply";
  }
  return done("");
}

}  // namespace dul
