// dul config CFG.yaml [key.path=value ...]   prints the fully resolved config (defaults filled in)
// dul config --schema FAMILY/NAME | FAMILY | root   prints keys with type, default and doc
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "apps/command.h"
#include "core/config/yaml_io.h"
#include "experiments/experiment_config.h"
#include "core/registry.h"

namespace dul::apps {
namespace {

void print_keys(const std::vector<KeyDoc>& keys, bool markdown) {
  if (markdown) {
    fmt::print("| key | type | default | description |\n|---|---|---|---|\n");
    for (const auto& k : keys) fmt::print("| `{}` | {} | `{}` | {} |\n", k.path, k.type, k.default_value, k.doc);
    return;
  }
  size_t wk = 0, wt = 0, wd = 0;
  for (const auto& k : keys) {
    wk = std::max(wk, k.path.size());
    wt = std::max(wt, k.type.size());
    wd = std::max(wd, k.default_value.size());
  }
  wt = std::min<size_t>(wt, 24);
  wd = std::min<size_t>(wd, 24);
  for (const auto& k : keys) fmt::print("  {:<{}}  {:<{}}  {:<{}}  {}\n", k.path, wk, k.type, wt, k.default_value, wd, k.doc);
}

void print_plugin_schema(const std::string& family, const PluginInfo& p, bool markdown) {
  if (markdown) {
    fmt::print("### {}/{}\n\n{}\n\n", family, p.name, p.doc);
  } else {
    fmt::print("{}/{}: {}\n", family, p.name, p.doc);
  }
  auto keys = p.schema();
  if (keys.empty()) {
    fmt::print(markdown ? "(no keys)\n\n" : "  (no keys)\n");
  } else {
    print_keys(keys, markdown);
    if (markdown) fmt::print("\n");
  }
}

int print_schema(const std::string& what, bool markdown) {
  if (what == "root") {
    print_keys(describe_options<ExperimentConfig>(), markdown);
    return 0;
  }
  const auto slash = what.find('/');
  const std::string family = what.substr(0, slash);
  const FamilyBase* fam = family_or_throw(family);
  if (!fam) throw Error("no " + family + " plugins are linked into this build");
  if (slash == std::string::npos) {
    for (const PluginInfo* p : fam->plugins()) print_plugin_schema(family, *p, markdown);
    return 0;
  }
  const std::string name = what.substr(slash + 1);
  const PluginInfo* p = fam->find(name);
  if (!p) fam->unknown(name, "");
  print_plugin_schema(family, *p, markdown);
  return 0;
}

}  // namespace

Runner setup_config(CLI::App& sub) {
  struct Args {
    std::string path;
    std::vector<std::string> overrides;
    std::string schema;
    bool check = false;
    bool markdown = false;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("config", a->path, "experiment config (YAML)");
  sub.add_option("overrides", a->overrides, "dotted overrides, e.g. optim.lr=1e-4 model.lora.rank=8");
  sub.add_option("--schema", a->schema, "print the keys of FAMILY/NAME, of every plugin of FAMILY, or of 'root'");
  sub.add_flag("--check", a->check, "validate only; print nothing on success");
  sub.add_flag("--markdown", a->markdown, "with --schema: a markdown table");
  return [a] {
    if (!a->schema.empty()) return print_schema(a->schema, a->markdown);
    if (a->path.empty()) throw Error("dul config: give a config file (or --schema FAMILY/NAME)");
    ResolvedConfig rc = resolve_experiment(a->path, a->overrides);
    if (!a->check) fmt::print("{}", emit_yaml(rc.resolved()));
    return 0;
  };
}

}  // namespace dul::apps
