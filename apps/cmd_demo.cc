// dul demo: the whole method on the embedded synthetic world.
//
// Until the model, data and retrieval parts land, this runs the foundation's own real job and
// says so: it resolves configs/demo/foundation.yaml, builds the optimizer and schedule through
// the registries, fits a small least-squares problem with them, and writes and re-reads the
// weights as safetensors.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <fmt/format.h>
#include <torch/torch.h>

#include "apps/command.h"
#include "core/config/yaml_io.h"
#include "experiments/experiment_config.h"
#include "core/log.h"
#include "core/optim/optimizer.h"
#include "core/optim/scheduler.h"
#include "core/tensor_io.h"

namespace dul::apps {

Runner setup_demo(CLI::App& sub) {
  auto config = std::make_shared<std::string>("builtin:configs/demo/foundation.yaml");
  auto out = std::make_shared<std::string>("runs/demo");
  sub.add_option("--config", *config, "demo config (the embedded one by default)")->capture_default_str();
  sub.add_option("--out", *out, "output folder")->capture_default_str();
  return [=] {
    spdlog::info("dul demo: the full pipeline is not built yet; running the foundation job "
                 "(config, registries, optimizer, schedule, safetensors)");
    ResolvedConfig rc = resolve_experiment(*config, {});
    torch::manual_seed(static_cast<uint64_t>(rc.config.run.seed));
    const int64_t steps = 200;
    torch::Tensor x = torch::randn({256, 8});
    torch::Tensor w_true = torch::randn({8, 1});
    torch::Tensor y = x.mm(w_true) + 0.01 * torch::randn({256, 1});
    torch::Tensor w = torch::zeros({8, 1}, torch::requires_grad());

    BuildContext ctx;
    ctx.objects["param_groups"] = ParamGroups{{"w", {w}, 1.0, false}};
    ctx.ints["total_steps"] = steps;
    auto opt = build_component<OptimizerFamily>(rc.config.optim, ctx);
    auto sched = build_component<SchedulerFamily>(rc.config.sched, ctx);
    sched->attach(*opt);
    double first = 0, last = 0;
    for (int64_t step = 0; step < steps; ++step) {
      sched->apply(*opt, step);
      opt->zero_grad();
      torch::Tensor loss = (x.mm(w) - y).pow(2).mean();
      loss.backward();
      opt->step();
      if (step == 0) first = loss.item<double>();
      last = loss.item<double>();
    }
    std::filesystem::create_directories(*out);
    const std::string path = *out + "/weights.safetensors";
    save_safetensors(path, {{"w", w}}, {{"producer", "dul demo (foundation)"}});
    torch::Tensor back = load_safetensors(path).at(0).second;
    fmt::print("optimizer {} + schedule {}: loss {:.4f} -> {:.6f} over {} steps; |w - w_true| = {:.4f}\n",
               rc.config.optim.type, rc.config.sched.type, first, last, steps,
               (back - w_true).norm().item<double>());
    fmt::print("weights written to {} and read back bitwise: {}\n", path, torch::equal(back, w.detach()));
    return last < first ? 0 : 1;
  };
}

}  // namespace dul::apps
