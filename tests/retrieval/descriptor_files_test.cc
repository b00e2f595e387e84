// Descriptor and label files that must be refused by name: a set that `dul descriptors` was
// swapping in when it stopped, and label files that are not regular files.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <string>
#include <vector>

#include "core/error.h"
#include "core/formats/npy.h"
#include "retrieval/descriptor_io.h"
#include "tests/test_util.h"

namespace dul {
namespace {

template <class Fn>
void expect_refused_by_name(Fn fn, const std::string& part) {
  try {
    fn();
    ADD_FAILURE() << "no error, expected: " << part;
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(DescriptorFiles, ASetHalfSwappedInIsRefused) {
  test::TempDir d;
  const std::vector<float> v(8, 0.5f);
  write_npy_f32(d.file("q.npy"), v.data(), {2, 4});
  EXPECT_EQ(load_descriptors(d.file("q.npy")).size(0), 2);
  test::write_text(d.file(kDescriptorSwapMarker), "swapping\n");
  expect_refused_by_name([&] { load_descriptors(d.file("q.npy")); },
                         "was being replaced when `dul descriptors` stopped");
}

TEST(DescriptorFiles, LabelFilesThatAreNotRegularFilesAreRefused) {
  test::TempDir d;
  expect_refused_by_name([] { load_labels("/dev/zero"); }, "/dev/zero: the label file is a character device");
  ASSERT_EQ(::mkfifo(d.file("fifo").c_str(), 0600), 0);
  expect_refused_by_name([&] { load_labels(d.file("fifo")); }, "the label file is a FIFO");
  expect_refused_by_name([&] { load_descriptors(d.file("fifo")); }, "the descriptor file is a FIFO");
}

}  // namespace
}  // namespace dul
