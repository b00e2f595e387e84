// The view groups that a COLMAP database's verified pairs make (geometry/colmap_database.h).
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include <sqlite3.h>

#include "core/error.h"
#include "geometry/colmap_database.h"
#include "tests/geometry/colmap_db_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

using Groups = std::vector<std::vector<std::string>>;

TEST(ColmapDatabase, VerifiedPairsAreReadByNameEitherWayRound) {
  test::TempDir d;
  test::write_colmap_database(d.file("db.db"), {"b.jpg", "a.jpg", "c.jpg"},
                              {{"a.jpg", "b.jpg", 120}, {"c.jpg", "b.jpg", 30}, {"a.jpg", "c.jpg", 0}});
  const auto pairs = read_verified_pairs(d.file("db.db"));
  ASSERT_EQ(pairs.size(), 2u);  // a pair of 0 rows is no verified pair
  // b.jpg is image 1: COLMAP's pair id orders by image id, not by name.
  EXPECT_EQ(pairs[0].first, "b.jpg");
  EXPECT_EQ(pairs[0].second, "a.jpg");
  EXPECT_EQ(pairs[0].inliers, 120);
  EXPECT_EQ(pairs[1].first, "b.jpg");
  EXPECT_EQ(pairs[1].second, "c.jpg");
  EXPECT_EQ(pairs[1].inliers, 30);
}

// The pairs COLMAP verified in copies of a database (a share of the list each) join the
// original; a pair in two copies, or a copy that is not there, fails the merge and leaves the
// original as it was.
TEST(ColmapDatabase, PartsVerifiedInCopiesAreMergedIntoTheOriginal) {
  test::TempDir d;
  const std::vector<std::string> names = {"a.jpg", "b.jpg", "c.jpg", "d.jpg"};
  test::write_colmap_database(d.file("db.db"), names, {});
  test::write_colmap_database(d.file("part1.db"), names, {{"a.jpg", "b.jpg", 50}, {"c.jpg", "d.jpg", 0}});
  test::write_colmap_database(d.file("part2.db"), names, {{"a.jpg", "c.jpg", 20}});
  merge_verified_parts(d.file("db.db"), {d.file("part1.db"), d.file("part2.db")});
  EXPECT_EQ(count_two_view_geometries(d.file("db.db")), 3u);
  const auto pairs = read_verified_pairs(d.file("db.db"));
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].second + pairs[1].second, "b.jpgc.jpg");

  test::write_colmap_database(d.file("again.db"), names, {{"b.jpg", "d.jpg", 30}, {"a.jpg", "b.jpg", 50}});
  try {
    merge_verified_parts(d.file("db.db"), {d.file("again.db")});
    FAIL() << "a pair merged twice";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(d.file("again.db")), std::string::npos) << e.what();
  }
  EXPECT_THROW(merge_verified_parts(d.file("db.db"), {d.file("absent.db")}), FormatError);
  EXPECT_FALSE(fs::exists(d.file("absent.db")));
  EXPECT_EQ(count_two_view_geometries(d.file("db.db")), 3u);  // b-d of the failed merge is not in
}

TEST(ColmapDatabase, AFileThatIsNoDatabaseIsNamed) {
  test::TempDir d;
  test::write_text(d.file("db.db"), "not sqlite at all, long enough to be read as a header........................");
  try {
    read_verified_pairs(d.file("db.db"));
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(d.file("db.db")), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_verified_pairs(d.file("missing.db")), FormatError);
}

TEST(ColmapDatabase, GroupsAreTheLargestFirstAndWeakPairsJoinNothing) {
  const std::vector<std::string> views = {"00", "01", "02", "03", "04", "05", "06"};
  const std::vector<VerifiedPair> pairs = {
      {"00", "04", 600}, {"01", "03", 500}, {"03", "06", 40}, {"06", "01", 15}, {"02", "05", 14}};  // below 15: no edge
  const Groups g = scene_groups(views, pairs, 15);
  EXPECT_EQ(g, (Groups{{"01", "03", "06"}, {"00", "04"}, {"02"}, {"05"}}));
  EXPECT_EQ(scene_groups(views, pairs, 16), (Groups{{"01", "03", "06"}, {"00", "04"}, {"02"}, {"05"}}));
  EXPECT_EQ(scene_groups(views, pairs, 41), (Groups{{"00", "04"}, {"01", "03"}, {"02"}, {"05"}, {"06"}}));
  EXPECT_EQ(scene_groups({"x"}, {{"x", "unknown", 900}}, 15), (Groups{{"x"}}));  // a pair outside the views is ignored
}

TEST(ColmapDatabase, DescriptorsAreReadByViewAndABadBlobIsNamed) {
  test::TempDir d;
  std::mt19937 rng(1);
  ViewDescriptors a{"a.jpg", 2, {}}, b{"b.jpg", 1, {}};
  for (auto* v : {&a, &a, &b}) {
    const auto desc = test::random_sift_descriptor(rng);
    v->data.insert(v->data.end(), desc.begin(), desc.end());
  }
  test::write_colmap_database(d.file("db.db"), {"b.jpg", "a.jpg"}, {}, {a, b});
  const auto views = read_descriptors(d.file("db.db"));
  ASSERT_EQ(views.size(), 2u);
  EXPECT_EQ(views[0].name, "b.jpg");  // image_id order
  EXPECT_EQ(views[0].data, b.data);
  EXPECT_EQ(views[1].rows, 2);
  EXPECT_EQ(views[1].data, a.data);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(d.file("db.db").c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE descriptors SET rows = 3 WHERE image_id = 2", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  try {
    read_descriptors(d.file("db.db"));
    FAIL() << "no error";
  } catch (const FormatError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("a.jpg's descriptor blob holds 256 bytes for 3 x 128"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace dul
