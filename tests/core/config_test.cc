#include <gtest/gtest.h>

#include "core/config/component.h"
#include "core/config/fields.h"
#include "core/config/loader.h"
#include "core/config/yaml_io.h"
#include "tests/test_util.h"

namespace dul {
namespace {

using test::TempDir;
using test::write_text;

enum class Mode { Fast, Exact };
const EnumTable<Mode>& enum_table(Mode) {
  static const EnumTable<Mode> t = {{"fast", Mode::Fast}, {"exact", Mode::Exact}};
  return t;
}

struct Inner {
  int64_t rank = 4;
  double alpha = 8.0;
  template <class V>
  void visit(V& v) {
    v("rank", rank, "adapter rank");
    v("alpha", alpha, "scaling numerator");
  }
  void validate() const { require(rank > 0, "rank", "must be > 0, got {}", rank); }
};

struct Outer {
  std::string name = "x";
  bool flag = false;
  int small = 1;
  float ratio = 0.5f;
  Mode mode = Mode::Fast;
  std::vector<int64_t> sizes{1, 2};
  std::array<double, 3> mean{0.5, 0.5, 0.5};
  std::optional<double> limit;
  Inner lora;
  template <class V>
  void visit(V& v) {
    v("name", name, "a name");
    v("flag", flag, "a flag");
    v("small", small, "an int");
    v("ratio", ratio, "a float");
    v("mode", mode, "fast or exact");
    v("sizes", sizes, "sizes");
    v("mean", mean, "three means");
    v("limit", limit, "optional limit");
    v("lora", lora, "adapter settings");
  }
};

ConfigNode parse(const std::string& yaml) { return parse_yaml(yaml, "test.yaml"); }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ConfigNode, KeepsLinesAndColumns) {
  ConfigNode n = parse("a: 1\nb:\n  c: 'text'\n  d: [1, 2]\n");
  ASSERT_TRUE(n.is_map());
  const ConfigNode::Entry* b = n.find_entry("b");
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->key_loc.line, 2);
  const ConfigNode::Entry* c = b->value.find_entry("c");
  EXPECT_EQ(c->key_loc.str(), "test.yaml:3:3");
  EXPECT_TRUE(c->value.quoted());
  EXPECT_FALSE(n.find("a")->quoted());
  EXPECT_EQ(b->value.find("d")->items().size(), 2u);
}

TEST(ConfigNode, RejectsDuplicateKeysAndSyntaxErrors) {
  EXPECT_NE(error_of([] { parse("a: 1\na: 2\n"); }).find("test.yaml:2:1: duplicate key 'a'"), std::string::npos);
  EXPECT_NE(error_of([] { parse("a: [1, 2\n"); }).find("YAML syntax error"), std::string::npos);
}

TEST(Fields, ReadsEveryTypeAndFillsDefaults) {
  Outer o = parse_options<Outer>(parse("name: run1\nflag: true\nsmall: 7\nratio: 1e-3\nmode: exact\nsizes: [3, 4, 5]\n"
                                       "mean: [0.1, 0.2, 0.3]\nlimit: 2.5\nlora: {rank: 16}\n"),
                                 "");
  EXPECT_EQ(o.name, "run1");
  EXPECT_TRUE(o.flag);
  EXPECT_EQ(o.small, 7);
  EXPECT_FLOAT_EQ(o.ratio, 1e-3f);
  EXPECT_EQ(o.mode, Mode::Exact);
  EXPECT_EQ(o.sizes, (std::vector<int64_t>{3, 4, 5}));
  EXPECT_DOUBLE_EQ(o.mean[2], 0.3);
  ASSERT_TRUE(o.limit.has_value());
  EXPECT_DOUBLE_EQ(*o.limit, 2.5);
  EXPECT_EQ(o.lora.rank, 16);
  EXPECT_DOUBLE_EQ(o.lora.alpha, 8.0);  // default kept
}

TEST(Fields, UnknownKeyNamesPathFileLineAndSuggestion) {
  std::string e = error_of([] { parse_options<Outer>(parse("name: a\nlora:\n  rnak: 3\n"), "model"); });
  EXPECT_NE(e.find("test.yaml:3:3: unknown key 'model.lora.rnak' (did you mean 'rank'?)"), std::string::npos) << e;
  EXPECT_NE(e.find("valid keys in 'model.lora': rank, alpha"), std::string::npos) << e;
}

TEST(Fields, WrongTypesNameExpectedAndFound) {
  auto err = [](const std::string& y) { return error_of([&] { parse_options<Outer>(parse(y), ""); }); };
  EXPECT_NE(err("small: 1.5\n").find("test.yaml:1:8: small: expected an integer, found '1.5'"), std::string::npos);
  EXPECT_NE(err("small: 99999999999\n").find("expected an integer in ["), std::string::npos);
  EXPECT_NE(err("ratio: '0.5'\n").find("ratio: expected a finite number, found the string \"0.5\""), std::string::npos);
  EXPECT_NE(err("ratio: .inf\n").find("ratio: expected a finite number, found '.inf'"), std::string::npos);
  EXPECT_NE(err("flag: maybe\n").find("flag: expected a bool (true or false), found 'maybe'"), std::string::npos);
  EXPECT_NE(err("mode: slow\n").find("mode: expected one of fast exact, found 'slow'"), std::string::npos);
  EXPECT_NE(err("sizes: 3\n").find("sizes: expected list of int, found '3'"), std::string::npos);
  EXPECT_NE(err("sizes: [1, x]\n").find("sizes.1: expected an integer, found 'x'"), std::string::npos);
  EXPECT_NE(err("mean: [1, 2]\n").find("mean: expected list of 3 float, found a list of 2 items"), std::string::npos);
  EXPECT_NE(err("lora: 3\n").find("lora: expected a mapping (section), found '3'"), std::string::npos);
  EXPECT_NE(err("name: {a: 1}\n").find("name: expected a string, found a mapping"), std::string::npos);
}

TEST(Fields, ValidateErrorsPointAtTheKey) {
  std::string e = error_of([] { parse_options<Outer>(parse("lora:\n  alpha: 1\n  rank: 0\n"), ""); });
  EXPECT_NE(e.find("test.yaml:3:9: lora.rank: must be > 0, got 0"), std::string::npos) << e;
}

TEST(Fields, WriteThenReadIsIdentity) {
  Outer o;
  o.name = "123";  // a string that looks like a number must survive
  o.limit = 0.1;
  o.ratio = 0.3f;
  ConfigNode written = write_options(o);
  ConfigNode reparsed = parse(emit_yaml(written));
  Outer back = parse_options<Outer>(reparsed, "");
  EXPECT_EQ(back.name, "123");
  EXPECT_DOUBLE_EQ(*back.limit, 0.1);
  EXPECT_FLOAT_EQ(back.ratio, 0.3f);
  EXPECT_EQ(emit_yaml(write_options(back)), emit_yaml(written));
}

TEST(Fields, DescribeListsEveryKeyWithDefaultAndDoc) {
  auto docs = describe_options<Outer>();
  std::vector<std::string> paths;
  for (const auto& d : docs) paths.push_back(d.path);
  EXPECT_EQ(paths, (std::vector<std::string>{"name", "flag", "small", "ratio", "mode", "sizes", "mean", "limit", "lora",
                                             "lora.rank", "lora.alpha"}));
  EXPECT_EQ(docs[5].default_value, "[1, 2]");
  EXPECT_EQ(docs[9].doc, "adapter rank");
}

TEST(Loader, BaseInheritanceIsRelativeAndOrdered) {
  TempDir d;
  write_text(d.file("base.yaml"), "a: 1\nsec: {x: 1, y: 2}\nlist: [1, 2]\n");
  write_text(d.file("other.yaml"), "b: 2\nsec: {y: 3}\n");
  write_text(d.file("sub/exp.yaml"), "_base_: [../base.yaml, ../other.yaml]\nsec: {z: 4}\nlist: [9]\n");
  ConfigNode n = load_config(d.file("sub/exp.yaml"));
  EXPECT_EQ(n.find("a")->text(), "1");
  EXPECT_EQ(n.find("b")->text(), "2");
  const ConfigNode* sec = n.find("sec");
  EXPECT_EQ(sec->find("x")->text(), "1");
  EXPECT_EQ(sec->find("y")->text(), "3");
  EXPECT_EQ(sec->find("z")->text(), "4");
  EXPECT_EQ(n.find("list")->items().size(), 1u);  // lists are replaced, not merged
  EXPECT_FALSE(n.has("_base_"));
  // Locations survive the merge: x still points into base.yaml.
  EXPECT_NE(sec->find_entry("x")->key_loc.file.find("base.yaml"), std::string::npos);
}

TEST(Loader, DeleteReplacesASection) {
  TempDir d;
  write_text(d.file("base.yaml"), "sec: {x: 1, y: 2}\n");
  write_text(d.file("exp.yaml"), "_base_: base.yaml\nsec: {_delete_: true, z: 3}\n");
  ConfigNode n = load_config(d.file("exp.yaml"));
  const ConfigNode* sec = n.find("sec");
  EXPECT_FALSE(sec->has("x"));
  EXPECT_FALSE(sec->has("_delete_"));
  EXPECT_EQ(sec->find("z")->text(), "3");
}

TEST(Loader, CycleAndMissingBaseAreErrors) {
  TempDir d;
  write_text(d.file("a.yaml"), "_base_: b.yaml\n");
  write_text(d.file("b.yaml"), "_base_: a.yaml\n");
  std::string e = error_of([&] { load_config(d.file("a.yaml")); });
  EXPECT_NE(e.find("_base_ cycle"), std::string::npos) << e;
  EXPECT_NE(e.find("b.yaml:1:9"), std::string::npos) << e;
  write_text(d.file("c.yaml"), "x: 1\n_base_: nothere.yaml\n");
  e = error_of([&] { load_config(d.file("c.yaml")); });
  EXPECT_NE(e.find("c.yaml:2:9: config file not found"), std::string::npos) << e;
  e = error_of([&] { load_config(d.file("absent.yaml")); });
  EXPECT_NE(e.find("absent.yaml"), std::string::npos) << e;
}

TEST(Overrides, AreTypedByYaml) {
  ConfigNode n = parse("a: {b: 1}\nlist: [{k: 1}, {k: 2}]\n");
  apply_overrides(n, {"a.b=2.5", "a.c=true", "new.deep.key=[1, 2]", "list.1.k=7", "a.s='1e-4'"});
  EXPECT_EQ(n.find("a")->find("b")->text(), "2.5");
  EXPECT_EQ(n.find("a")->find("c")->text(), "true");
  EXPECT_EQ(n.find("new")->find("deep")->find("key")->items().size(), 2u);
  EXPECT_EQ(n.find("list")->items()[1].find("k")->text(), "7");
  EXPECT_TRUE(n.find("a")->find("s")->quoted());
  EXPECT_EQ(n.find("a")->find("b")->loc().file, "command line (a.b=2.5)");
}

TEST(Overrides, BadFormsAreErrors) {
  ConfigNode n = parse("a: 1\nlist: [1]\n");
  EXPECT_NE(error_of([&] { apply_overrides(n, {"noequals"}); }).find("expected an override"), std::string::npos);
  EXPECT_NE(error_of([&] { apply_overrides(n, {"a.b=1"}); }).find("cannot set 'b' inside '1'"), std::string::npos);
  EXPECT_NE(error_of([&] { apply_overrides(n, {"list.3=1"}); }).find("index 3 is out of range"), std::string::npos);
  EXPECT_NE(error_of([&] { apply_overrides(n, {"a..b=1"}); }).find("empty key"), std::string::npos);
}

}  // namespace
}  // namespace dul

namespace dul {
namespace {
TEST(Embedded, BuiltinConfigsLoadWithTheirBases) {
  ConfigNode n = load_config("builtin:configs/demo/train.yaml");
  EXPECT_EQ(n.find("run")->find("name")->text(), "demo");
  EXPECT_EQ(n.find("run")->find("output_dir")->text(), "runs");  // from builtin:configs/base.yaml
  EXPECT_THROW(load_config("builtin:configs/none.yaml"), ConfigError);
}
}  // namespace
}  // namespace dul

namespace dul {
namespace {
TEST(Overrides, AppendToListsExpandShorthandsAndDeleteSections) {
  ConfigNode n = parse_yaml("hooks: [logger, {type: checkpoint}]\nlosses: {a: {}, b: {}}\n", "t.yaml");
  apply_overrides(n, {"hooks.0.every_steps=3", "hooks.2.type=timing", "losses._delete_=true", "losses.c.kind=mse"});
  const auto& hooks = n.find("hooks")->items();
  ASSERT_EQ(hooks.size(), 3u);
  EXPECT_EQ(hooks[0].find("type")->text(), "logger");
  EXPECT_EQ(hooks[0].find("every_steps")->text(), "3");
  EXPECT_EQ(hooks[2].find("type")->text(), "timing");
  EXPECT_FALSE(n.find("losses")->has("a"));
  EXPECT_TRUE(n.find("losses")->has("c"));
}
}  // namespace
}  // namespace dul
