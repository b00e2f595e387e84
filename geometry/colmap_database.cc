#include "geometry/colmap_database.h"

#include <algorithm>
#include <map>
#include <numeric>

#include <sqlite3.h>

#include "core/error.h"

namespace dul {
namespace {

// COLMAP's pair_id: image_id1 * 2^31-1 + image_id2, with image_id1 < image_id2.
constexpr long long kMaxImageId = 2147483647LL;

struct Database {
  sqlite3* db = nullptr;
  std::string path;
  explicit Database(const std::string& p) : path(p) {
    if (sqlite3_open_v2(p.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
      const std::string why = db ? sqlite3_errmsg(db) : "out of memory";
      sqlite3_close(db);
      throw FormatError(p + ": not readable as a COLMAP database (" + why + ")");
    }
  }
  ~Database() { sqlite3_close(db); }
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  // Runs `sql`, calling row(statement) for each result row.
  template <class F>
  void each_row(const char* sql, F row) const {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK) {
      const std::string why = sqlite3_errmsg(db);
      sqlite3_finalize(st);
      throw FormatError(path + ": not a COLMAP database (" + why + ")");
    }
    int rc = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) row(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) throw FormatError(path + ": reading failed (" + std::string(sqlite3_errstr(rc)) + ")");
  }
};

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

std::vector<VerifiedPair> read_verified_pairs(const std::string& database_path) {
  const Database d(database_path);
  std::map<long long, std::string> names;
  d.each_row("SELECT image_id, name FROM images", [&](sqlite3_stmt* st) {
    names[sqlite3_column_int64(st, 0)] = reinterpret_cast<const char*>(sqlite3_column_text(st, 1));
  });
  std::vector<VerifiedPair> pairs;
  d.each_row("SELECT pair_id, rows FROM two_view_geometries WHERE rows > 0", [&](sqlite3_stmt* st) {
    const long long pair_id = sqlite3_column_int64(st, 0);
    const long long second = pair_id % kMaxImageId, first = pair_id / kMaxImageId;
    if (!names.count(first) || !names.count(second))
      throw FormatError(database_path + ": pair " + std::to_string(pair_id) +
                        " names an image the database does not hold");
    pairs.push_back({names[first], names[second], sqlite3_column_int(st, 1)});
  });
  return pairs;
}

std::vector<std::vector<std::string>> scene_groups(const std::vector<std::string>& views,
                                                   const std::vector<VerifiedPair>& pairs, int min_inliers) {
  std::map<std::string, int> index;
  for (const auto& v : views) index.emplace(v, static_cast<int>(index.size()));
  std::vector<int> parent(index.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& p : pairs) {
    if (p.inliers < min_inliers || !index.count(p.first) || !index.count(p.second)) continue;
    parent[find_root(parent, index[p.first])] = find_root(parent, index[p.second]);
  }
  std::map<int, std::vector<std::string>> by_root;
  for (const auto& [name, i] : index) by_root[find_root(parent, i)].push_back(name);  // names arrive sorted
  std::vector<std::vector<std::string>> groups;
  for (auto& [root, names] : by_root) groups.push_back(std::move(names));
  std::sort(groups.begin(), groups.end(), [](const auto& a, const auto& b) {
    return a.size() != b.size() ? a.size() > b.size() : a.front() < b.front();
  });
  return groups;
}

}  // namespace dul
