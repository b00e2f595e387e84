#include "tests/geometry/colmap_db_fixture.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include <sqlite3.h>

namespace dul::test {

void write_colmap_database(const std::string& path, const std::vector<std::string>& names,
                           const std::vector<VerifiedPair>& pairs, const std::vector<ViewDescriptors>& descriptors) {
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
  exec("CREATE TABLE matches (pair_id INTEGER PRIMARY KEY, rows INTEGER, cols INTEGER, data BLOB)");
  std::map<std::string, long long> id;
  for (const auto& n : names) {
    id[n] = static_cast<long long>(id.size()) + 1;
    exec("INSERT INTO images VALUES (" + std::to_string(id[n]) + ", '" + n + "', 1)");
  }
  for (const auto& p : pairs) {
    const long long a = std::min(id.at(p.first), id.at(p.second)), b = std::max(id.at(p.first), id.at(p.second));
    exec("INSERT INTO two_view_geometries VALUES (" + std::to_string(a * 2147483647LL + b) + ", " +
         std::to_string(p.inliers) + ", 2, NULL, 2)");
    exec("INSERT INTO matches VALUES (" + std::to_string(a * 2147483647LL + b) + ", 0, 2, NULL)");
  }
  exec("CREATE TABLE descriptors (image_id INTEGER PRIMARY KEY, rows INTEGER, cols INTEGER, data BLOB)");
  for (const auto& v : descriptors) {
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db, "INSERT INTO descriptors VALUES (?, ?, 128, ?)", -1, &st, nullptr);
    sqlite3_bind_int64(st, 1, id.at(v.name));
    sqlite3_bind_int(st, 2, v.rows);
    sqlite3_bind_blob(st, 3, v.data.data(), static_cast<int>(v.data.size()), SQLITE_TRANSIENT);
    const int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) throw std::runtime_error(path + ": descriptors of " + v.name + " not written");
  }
  sqlite3_close(db);
}

std::vector<uint8_t> random_sift_descriptor(std::mt19937& rng) {
  std::gamma_distribution<double> g(0.6, 1.0);  // SIFT's histograms: many small bins, a few large
  std::vector<double> v(128);
  double len = 0;
  for (auto& x : v) {
    x = g(rng);
    len += x * x;
  }
  std::vector<uint8_t> out(128);
  for (int k = 0; k < 128; ++k) out[k] = static_cast<uint8_t>(std::min(255.0, std::round(v[k] / std::sqrt(len) * 512)));
  return out;
}

}  // namespace dul::test
