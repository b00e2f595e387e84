#include <gtest/gtest.h>

#include <torch/torch.h>

#include <cstring>
#include <filesystem>
#include <set>

#include "core/error.h"
#include "core/io/safetensors.h"
#include "core/io/tensor_io.h"
#include "tests/test_util.h"

namespace dul {
namespace {

using test::TempDir;

// A file built byte by byte, independent of our writer.
std::string raw_file(const std::string& header, const std::string& data, int64_t declared_len = -1) {
  uint64_t n = declared_len >= 0 ? static_cast<uint64_t>(declared_len) : header.size();
  std::string out(8, '\0');
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((n >> (8 * i)) & 0xff);
  return out + header + data;
}

std::string open_error(const std::string& path) {
  try {
    SafetensorsFile::open(path);
  } catch (const FormatError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(Safetensors, RoundTripsEveryDtypeBitwise) {
  TempDir d;
  NamedTensors in;
  in.emplace_back("f64", torch::randn({2, 3}, torch::kFloat64));
  in.emplace_back("f32", torch::randn({4}, torch::kFloat32));
  in.emplace_back("f16", torch::randn({3, 1}).to(torch::kFloat16));
  in.emplace_back("bf16", torch::randn({5}).to(torch::kBFloat16));
  in.emplace_back("i64", torch::randint(-1000, 1000, {7}, torch::kInt64));
  in.emplace_back("i32", torch::randint(-1000, 1000, {2, 2}, torch::kInt32));
  in.emplace_back("i16", torch::randint(-1000, 1000, {3}, torch::kInt16));
  in.emplace_back("i8", torch::randint(-100, 100, {9}, torch::kInt8));
  in.emplace_back("u8", torch::randint(0, 255, {1, 2, 3}, torch::kUInt8));
  in.emplace_back("bool", torch::rand({6}) > 0.5);
  in.emplace_back("scalar", torch::tensor(3.5));
  in.emplace_back("empty", torch::zeros({0, 4}));
  in.emplace_back("strided", torch::arange(12, torch::kFloat32).reshape({3, 4}).t());  // non-contiguous
  const std::string path = d.file("all.safetensors");
  save_safetensors(path, in, {{"format", "pt"}, {"note", "round trip"}});

  SafetensorsFile f = SafetensorsFile::open(path);
  EXPECT_EQ(f.metadata().at("note"), "round trip");
  NamedTensors out = load_safetensors(path);
  ASSERT_EQ(out.size(), in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(out[i].first, in[i].first);
    EXPECT_EQ(out[i].second.scalar_type(), in[i].second.scalar_type()) << in[i].first;
    EXPECT_EQ(out[i].second.sizes(), in[i].second.sizes()) << in[i].first;
    EXPECT_TRUE(torch::equal(out[i].second, in[i].second)) << in[i].first;
  }
  // 8-byte alignment of the buffer, as the reference writer does.
  uint64_t n = 0;
  std::string bytes = test::read_text(path);
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<uint8_t>(bytes[i]);
  EXPECT_EQ((8 + n) % 8, 0u);
}

TEST(Safetensors, ReadsAFileWrittenByHand) {
  TempDir d;
  float v[3] = {1.0f, -2.0f, 0.5f};
  std::string data(reinterpret_cast<const char*>(v), sizeof v);
  data += std::string("\x01\x02", 2);
  // Keys out of offset order and trailing-space padding are both legal.
  std::string header = R"({"b":{"dtype":"U8","shape":[2],"data_offsets":[12,14]},)"
                       R"("a":{"dtype":"F32","shape":[3],"data_offsets":[0,12]},"__metadata__":{"k":"v"}}   )";
  test::write_bytes(d.file("hand.safetensors"), raw_file(header, data));
  SafetensorsFile f = SafetensorsFile::open(d.file("hand.safetensors"));
  ASSERT_EQ(f.tensors().size(), 2u);
  EXPECT_EQ(f.tensors()[0].name, "b");  // header order is kept
  torch::Tensor a = read_tensor(f, f.at("a"));
  EXPECT_TRUE(torch::equal(a, torch::tensor({1.0f, -2.0f, 0.5f})));
  EXPECT_EQ(read_tensor(f, f.at("b"))[1].item<uint8_t>(), 2);
  EXPECT_EQ(f.total_numel(), 5);
}

// Loaded tensors view the file's mapping (no copy when aligned): they outlive the file object,
// and writing into them changes neither the file nor a second load.
TEST(Safetensors, LoadedTensorsViewTheMappingAndMayBeWritten) {
  TempDir d;
  const torch::Tensor w = torch::arange(12, torch::kFloat).view({3, 4});
  save_safetensors(d.file("w.safetensors"), {{"w", w}, {"b", torch::ones({5}, torch::kHalf)}});
  const std::string before = test::read_text(d.file("w.safetensors"));
  torch::Tensor a;
  {
    const SafetensorsFile f = SafetensorsFile::open(d.file("w.safetensors"));
    a = read_tensor(f, f.at("w"));
    EXPECT_EQ(static_cast<const void*>(a.data_ptr()),
              static_cast<const void*>(f.data(f.at("w"))));  // a view, not a copy
  }
  EXPECT_TRUE(torch::equal(a, w));  // the mapping lives on with the tensor
  a.mul_(-1);
  EXPECT_EQ(a[2][3].item<float>(), -11.0f);
  EXPECT_EQ(test::read_text(d.file("w.safetensors")), before);
  const auto again = load_safetensors(d.file("w.safetensors"));
  EXPECT_TRUE(torch::equal(again[0].second, w));
  // An in-memory image has no mapping to view: its tensors are copies.
  const SafetensorsFile mem =
      SafetensorsFile::from_bytes(reinterpret_cast<const uint8_t*>(before.data()), before.size(), "mem");
  EXPECT_TRUE(torch::equal(read_tensor(mem, mem.at("w")), w));
  EXPECT_NE(static_cast<const void*>(read_tensor(mem, mem.at("w")).data_ptr()),
            static_cast<const void*>(mem.data(mem.at("w"))));
}

struct Malformed {
  const char* name;
  std::string bytes;
  const char* expect;
};

TEST(Safetensors, RejectsMalformedFilesEachWithItsOwnMessage) {
  const std::string f4(4, '\0');
  auto hdr = [](const std::string& body) { return raw_file(body, std::string(4, '\0')); };
  std::vector<Malformed> cases = {
      {"short", std::string("\x01\x00", 2), "too short for the 8-byte header length"},
      {"huge_header", raw_file("{}", "", 200ll * 1024 * 1024), "exceeds the limit"},
      {"past_end", raw_file("{}", "", 1000), "runs past the end of the file"},
      {"not_json_start", raw_file("[1,2]", ""), "header does not start with '{'"},
      {"bad_json", hdr(R"({"a":{"dtype":"F32",)"), "header is not valid JSON"},
      {"dup_name",
       hdr(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})"),
       "duplicate tensor name 'a'"},
      {"unknown_dtype", hdr(R"({"a":{"dtype":"F8_E4M3","shape":[4],"data_offsets":[0,4]}})"),
       "tensor 'a': unsupported dtype 'F8_E4M3'"},
      {"missing_field", hdr(R"({"a":{"dtype":"F32","shape":[1]}})"), "tensor 'a': missing 'data_offsets'"},
      {"bad_shape", hdr(R"({"a":{"dtype":"F32","shape":[-1],"data_offsets":[0,4]}})"),
       "tensor 'a': shape must hold non-negative integers"},
      {"size_mismatch", hdr(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,4]}})"),
       "tensor 'a': shape [2] x F32 needs 8 bytes but data_offsets span 4"},
      {"outside", hdr(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})"),
       "tensor 'a': data_offsets [0, 8] lie outside the data buffer of 4 bytes"},
      {"reversed", hdr(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[4,0]}})"), "end before they begin"},
      {"overlap",
       raw_file(
           R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"b":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})",
           std::string(8, '\0')),
       "overlaps tensor"},
      {"gap", raw_file(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})", std::string(8, '\0')),
       "4 bytes before tensor 'a' belong to no tensor"},
      {"trailing", raw_file(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})", std::string(12, '\0')),
       "8 bytes after the last tensor belong to no tensor"},
      {"bad_metadata", hdr(R"({"__metadata__":{"k":3},"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})"),
       "__metadata__ value of 'k' is not a string"},
      {"unknown_field", hdr(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4],"x":1}})"),
       "tensor 'a': unknown field 'x'"},
      {"overflow", hdr(R"({"a":{"dtype":"F32","shape":[4294967296,4294967296],"data_offsets":[0,4]}})"),
       "is too large"},
      {"entry_not_object", hdr(R"({"a":[1,2]})"), "tensor 'a': header entry is not an object"},
      {"offsets_not_pair", hdr(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0]}})"),
       "data_offsets must be [begin, end]"},
  };
  TempDir d;
  std::set<std::string> seen;
  for (const auto& c : cases) {
    const std::string path = d.file(std::string(c.name) + ".safetensors");
    test::write_bytes(path, c.bytes);
    std::string e = open_error(path);
    EXPECT_NE(e.find(path + ": "), std::string::npos) << c.name << ": " << e;
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.name << ": " << e;
    seen.insert(c.expect);
  }
  EXPECT_EQ(seen.size(), cases.size());
  EXPECT_NE(open_error(d.file("absent.safetensors")).find("cannot open"), std::string::npos);
}

TEST(Safetensors, WritesAtomicallyLeavingNoTemporaries) {
  TempDir d;
  const std::string path = d.file("w.safetensors");
  save_safetensors(path, {{"x", torch::ones({2})}});
  save_safetensors(path, {{"x", torch::zeros({3})}});  // replaces
  EXPECT_EQ(load_safetensors(path)[0].second.numel(), 3);
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(d.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST(Safetensors, TruncationAtEveryLengthIsRejectedNotCrashed) {
  TempDir d;
  const std::string path = d.file("t.safetensors");
  save_safetensors(path, {{"a", torch::randn({3, 3})}, {"b", torch::randn({5})}});
  const std::string full = test::read_text(path);
  for (size_t len = 0; len < full.size(); ++len) {
    test::write_bytes(d.file("cut.safetensors"), full.substr(0, len));
    EXPECT_THROW(SafetensorsFile::open(d.file("cut.safetensors")), FormatError) << len;
  }
}

}  // namespace
}  // namespace dul
