#include "tests/geometry/colmap_db_fixture.h"

#include <algorithm>
#include <map>
#include <stdexcept>

#include <sqlite3.h>

namespace dul::test {

void write_colmap_database(const std::string& path, const std::vector<std::string>& names,
                           const std::vector<VerifiedPair>& pairs) {
  sqlite3* db = nullptr;
  if (sqlite3_open(path.c_str(), &db) != SQLITE_OK) throw std::runtime_error("cannot create " + path);
  auto exec = [&](const std::string& sql) {
    char* err = nullptr;
    if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string why = err ? err : "?";
      sqlite3_free(err);
      sqlite3_close(db);
      throw std::runtime_error(path + ": " + why);
    }
  };
  exec("CREATE TABLE images (image_id INTEGER PRIMARY KEY, name TEXT UNIQUE, camera_id INTEGER)");
  exec(
      "CREATE TABLE two_view_geometries (pair_id INTEGER PRIMARY KEY, rows INTEGER, cols INTEGER, data BLOB, config "
      "INTEGER)");
  std::map<std::string, long long> id;
  for (const auto& n : names) {
    id[n] = static_cast<long long>(id.size()) + 1;
    exec("INSERT INTO images VALUES (" + std::to_string(id[n]) + ", '" + n + "', 1)");
  }
  for (const auto& p : pairs) {
    const long long a = std::min(id.at(p.first), id.at(p.second)), b = std::max(id.at(p.first), id.at(p.second));
    exec("INSERT INTO two_view_geometries VALUES (" + std::to_string(a * 2147483647LL + b) + ", " +
         std::to_string(p.inliers) + ", 2, NULL, 2)");
  }
  sqlite3_close(db);
}

}  // namespace dul::test
