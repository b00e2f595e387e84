#include "geometry/colmap_database.h"

#include <algorithm>
#include <cstring>
#include <map>
#include <numeric>

#include <sqlite3.h>
#include <unistd.h>

#include "core/error.h"

namespace dul {
namespace {

// COLMAP's pair_id: image_id1 * 2^31-1 + image_id2, with image_id1 < image_id2.
constexpr long long kMaxImageId = 2147483647LL;

struct Database {
  sqlite3* db = nullptr;
  std::string path;
  explicit Database(const std::string& p, int flags = SQLITE_OPEN_READONLY) : path(p) {
    if (sqlite3_open_v2(p.c_str(), &db, flags, nullptr) != SQLITE_OK) {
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

  // Runs statements that return no rows; `what` names the step in the error.
  void exec(const std::string& sql, const std::string& what) const {
    char* message = nullptr;
    if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message) != SQLITE_OK) {
      const std::string why = message ? message : sqlite3_errmsg(db);
      sqlite3_free(message);
      throw FormatError(path + ": " + what + " failed (" + why + ")");
    }
  }
};

// SQL's single-quoted string literal of `text`.
std::string sql_quoted(const std::string& text) {
  std::string q = "'";
  for (const char c : text) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::map<long long, std::string> image_names(const Database& d) {
  std::map<long long, std::string> names;
  d.each_row("SELECT image_id, name FROM images", [&](sqlite3_stmt* st) {
    const auto* name = reinterpret_cast<const char*>(sqlite3_column_text(st, 1));
    if (!name) throw FormatError(d.path + ": image " + std::to_string(sqlite3_column_int64(st, 0)) + " has no name");
    names[sqlite3_column_int64(st, 0)] = name;
  });
  return names;
}

// The two image names of a pair_id, checked against the images table.
std::pair<std::string, std::string> pair_names(const Database& d, const std::map<long long, std::string>& names,
                                               long long pair_id) {
  const long long second = pair_id % kMaxImageId, first = pair_id / kMaxImageId;
  if (!names.count(first) || !names.count(second))
    throw FormatError(d.path + ": pair " + std::to_string(pair_id) + " names an image the database does not hold");
  return {names.at(first), names.at(second)};
}

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

void merge_verified_parts(const std::string& into, const std::vector<std::string>& parts) {
  const Database d(into, SQLITE_OPEN_READWRITE);
  for (const auto& part : parts) {
    if (::access(part.c_str(), R_OK) != 0)
      throw FormatError(part + ": no such database to merge");  // ATTACH would create it
    // One part at a time: SQLite attaches at most 10 databases, and detaches none within a transaction.
    d.exec("ATTACH DATABASE " + sql_quoted(part) + " AS part", "attaching " + part);
    try {
      d.exec(
          "BEGIN; INSERT INTO main.matches SELECT * FROM part.matches; "
          "INSERT INTO main.two_view_geometries SELECT * FROM part.two_view_geometries; COMMIT",
          "merging the pairs verified in " + part);
    } catch (const FormatError&) {
      sqlite3_exec(d.db, "ROLLBACK", nullptr, nullptr, nullptr);  // this part adds nothing
      throw;
    }
    d.exec("DETACH DATABASE part", "detaching " + part);
  }
}

std::vector<VerifiedPair> read_verified_pairs(const std::string& database_path) {
  const Database d(database_path);
  const auto names = image_names(d);
  std::vector<VerifiedPair> pairs;
  d.each_row("SELECT pair_id, rows FROM two_view_geometries WHERE rows > 0", [&](sqlite3_stmt* st) {
    auto [first, second] = pair_names(d, names, sqlite3_column_int64(st, 0));
    pairs.push_back({std::move(first), std::move(second), sqlite3_column_int(st, 1)});
  });
  return pairs;
}

size_t count_two_view_geometries(const std::string& database_path) {
  const Database d(database_path);
  size_t n = 0;
  d.each_row("SELECT COUNT(*) FROM two_view_geometries",
             [&](sqlite3_stmt* st) { n = static_cast<size_t>(sqlite3_column_int64(st, 0)); });
  return n;
}

std::vector<ViewDescriptors> read_descriptors(const std::string& database_path) {
  const Database d(database_path);
  const auto names = image_names(d);
  std::vector<ViewDescriptors> views;
  d.each_row("SELECT image_id, rows, cols, data FROM descriptors ORDER BY image_id", [&](sqlite3_stmt* st) {
    const long long id = sqlite3_column_int64(st, 0);
    const long long rows = sqlite3_column_int64(st, 1), cols = sqlite3_column_int64(st, 2);
    const std::string name = names.count(id) ? names.at(id) : "image_id " + std::to_string(id);
    if (!names.count(id)) throw FormatError(database_path + ": descriptors of " + name + ", which is no image");
    if (rows > 0 && cols != 128)
      throw FormatError(database_path + ": " + name + "'s descriptors are " + std::to_string(cols) +
                        " wide; SIFT's are 128");
    const auto* blob = static_cast<const uint8_t*>(sqlite3_column_blob(st, 3));
    const long long bytes = sqlite3_column_bytes(st, 3);
    if (rows < 0 || rows > (1 << 24) || bytes != rows * std::max(cols, 0LL))
      throw FormatError(database_path + ": " + name + "'s descriptor blob holds " + std::to_string(bytes) +
                        " bytes for " + std::to_string(rows) + " x " + std::to_string(cols));
    ViewDescriptors v{name, static_cast<int>(rows), {}};
    if (bytes > 0) v.data.assign(blob, blob + bytes);
    views.push_back(std::move(v));
  });
  return views;
}

std::vector<PairMatches> read_raw_matches(const std::string& database_path) {
  const Database d(database_path);
  const auto names = image_names(d);
  std::vector<PairMatches> pairs;
  d.each_row("SELECT pair_id, rows, cols, data FROM matches WHERE rows > 0 ORDER BY pair_id", [&](sqlite3_stmt* st) {
    auto [first, second] = pair_names(d, names, sqlite3_column_int64(st, 0));
    const long long rows = sqlite3_column_int64(st, 1), cols = sqlite3_column_int64(st, 2);
    const long long bytes = sqlite3_column_bytes(st, 3);
    if (cols != 2 || bytes != rows * 2 * static_cast<long long>(sizeof(uint32_t)))
      throw FormatError(database_path + ": the matches of " + first + " and " + second + " hold " +
                        std::to_string(bytes) + " bytes for " + std::to_string(rows) + " x " + std::to_string(cols));
    PairMatches p{std::move(first), std::move(second), std::vector<std::array<uint32_t, 2>>(rows)};
    std::memcpy(p.matches.data(), sqlite3_column_blob(st, 3), bytes);
    pairs.push_back(std::move(p));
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
  groups.reserve(by_root.size());
  for (auto& [root, names] : by_root) groups.push_back(std::move(names));
  std::sort(groups.begin(), groups.end(), [](const auto& a, const auto& b) {
    return a.size() != b.size() ? a.size() > b.size() : a.front() < b.front();
  });
  return groups;
}

}  // namespace dul
