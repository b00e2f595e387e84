// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
// The command declarations and setups that registered themselves (apps/command.h). Torch-free
// and needing no other source of ours (core/error.h is a header): the router links it.
#include <algorithm>
#include <map>
#include <string>

#include "apps/command.h"
#include "core/error.h"

namespace dul::apps {
namespace {

struct Declared {
  CommandInfo info;
  std::string source;
};
struct Registered {
  Setup setup;
  Reach reach;
  std::string source;
};

std::vector<Declared>& declarations() {
  static std::vector<Declared> d;
  return d;
}
std::multimap<std::string, Registered>& setups() {
  static std::multimap<std::string, Registered> s;
  return s;
}

int group_rank(const std::string& group) {
  const char* const order[] = {kRunGroup, kDataGroup, kInspectGroup};
  for (int i = 0; i < 3; ++i)
    if (group == order[i]) return i;
  return -1;
}

[[noreturn]] void fail(const std::string& what) { throw RegistryError(what); }

}  // namespace

CommandDeclaration::CommandDeclaration(const CommandInfo& info, const char* source) {
  declarations().push_back({info, source});
}

CommandSetup::CommandSetup(const char* command, Setup setup, Reach reach, const char* source) {
  setups().emplace(command, Registered{setup, reach, source});
}

bool runs_in_lite(const CommandInfo& command, const std::string& sub) {
  const std::string lite = command.lite;
  if (lite == "*") return true;
  if (lite.empty() || sub.empty()) return false;
  return (" " + lite + " ").find(" " + sub + " ") != std::string::npos;
}

std::vector<CommandInfo> declared_commands() {
  std::vector<Declared> all = declarations();
  for (const Declared& d : all)
    if (group_rank(d.info.group) < 0)
      fail(d.source + ": the command '" + d.info.name + "' is in the help group '" + d.info.group +
           "', not one of apps/command.h's");
  std::sort(all.begin(), all.end(), [](const Declared& a, const Declared& b) {
    const int ga = group_rank(a.info.group), gb = group_rank(b.info.group);
    return ga != gb ? ga < gb : std::string(a.info.name) < b.info.name;
  });
  std::vector<CommandInfo> out;
  for (size_t i = 0; i < all.size(); ++i) {
    if (i > 0 && std::string(all[i].info.name) == all[i - 1].info.name)
      fail("the command '" + std::string(all[i].info.name) + "' is declared twice (" + all[i - 1].source + ", " +
           all[i].source + ")");
    out.push_back(all[i].info);
  }
  return out;
}

std::vector<Command> linked_commands(bool lite) {
  const std::vector<CommandInfo> declared = declared_commands();
  std::map<std::string, const CommandInfo*> by_name;
  for (const CommandInfo& c : declared) by_name[c.name] = &c;
  std::map<std::string, std::map<Reach, const Registered*>> linked;
  for (const auto& [name, r] : setups()) {
    if (!by_name.count(name))
      fail(r.source + ": a setup for the command '" + name + "', which no apps/cmd_*.h declares");
    if (r.reach == Reach::TorchOnly && lite)
      fail(r.source + ": the setup of '" + name + "' is TorchOnly but linked into dul-lite");
    auto& slot = linked[name][r.reach];
    if (slot) fail("two setups for the command '" + name + "' (" + slot->source + ", " + r.source + ")");
    slot = &r;
  }
  std::vector<Command> out;
  for (const CommandInfo& c : declared) {
    Command cmd{c, nullptr};
    auto it = linked.find(c.name);
    const bool lite_form = *c.lite != '\0';
    const Registered* own = nullptr;
    if (it != linked.end()) {
      auto& by_reach = it->second;
      if (by_reach.count(Reach::LiteToo) && !lite_form)
        fail(by_reach[Reach::LiteToo]->source + ": the setup of '" + c.name +
             "' is LiteToo, but its declaration gives dul-lite no form of it (its `lite` is empty)");
      own = by_reach.count(Reach::TorchOnly) ? by_reach[Reach::TorchOnly] : by_reach[Reach::LiteToo];
    }
    if (lite && lite_form && !own)
      fail(std::string("dul-lite runs forms of '") + c.name +
           "' (its declaration's `lite`), but no LiteToo setup of it is linked");
    if (!lite && !own) fail(std::string("the command '") + c.name + "' is declared but no setup of it is linked");
    cmd.setup = own ? own->setup : nullptr;
    out.push_back(cmd);
  }
  return out;
}

}  // namespace dul::apps
