// validation: every N epochs, the model's retrieval metrics on the dataset's evaluation sets
// (University-1652's test split, SUES-200's per altitude), written to the trainer's metrics (so
// the checkpoint hook can keep the best) and logged. A subset of the drone queries keeps it
// quick. With data.val_places > 0 it scores the held-out training places; otherwise the
// evaluation sets, which on real benchmarks are the test split: not for model selection.
#include <fmt/format.h>
#include "core/registry/build_context.h"
#include "experiments/validation_hook_options.h"

#include "core/runtime/log.h"
#include "core/train/hook.h"
#include "core/train/task.h"
#include "experiments/model_task.h"
#include "retrieval/dataset_eval.h"
#include "retrieval/metric_family.h"

namespace dul {
namespace {

class ValidationHook final : public Hook {
 public:
  // The metric is built now, so that one that cannot score these descriptors stops the run before
  // its first epoch rather than after it.
  explicit ValidationHook(ValidationOptions o) : o_(std::move(o)) { build_metric(o_.eval); }
  void after_epoch(TrainerHost& h) override {
    if (h.state().epoch % o_.every_epochs != 0) return;
    auto* host = dynamic_cast<ModelTask*>(&h.task());
    if (!host) throw Error("validation: the task '" + h.task_name() + "' has no model to validate");
    if (o_.dataset.enabled() && !other_) {
      BuildContext ctx;
      other_ = build_component<DatasetFamily>(o_.dataset, ctx);
    }
    CrossViewDataset& data = other_ ? *other_ : host->dataset();
    DiffusionUavLoc& model = host->model();
    const bool was_training = model->is_training();
    // The held-out places (data.val_places) when there are any, else the evaluation sets.
    const bool held_out = !data.validation_sets().empty();
    const auto& sets = held_out ? data.validation_sets() : data.eval_sets();
    const DatasetEvalResult r = evaluate_model(model, data, sets, o_.eval);
    model->train(was_training);
    // Keys "val/drone->satellite/R@1" (per altitude "val/150/..."): the held-out set is named "val".
    const auto m = r.flat(held_out ? "" : "val/");
    h.set_metrics(m);
    if (h.is_main()) {
      std::string line;
      for (const auto& row : r.rows)
        line += fmt::format("{}{}: R@1 {:.2f} AP {:.2f}; ", row.set.empty() || row.set == "val" ? "" : row.set + " m ",
                            row.direction, row.report.metrics.r1, row.report.metrics.ap);
      spdlog::info("validation after epoch {}: {}", h.state().epoch, line);
    }
  }
  int order() const override { return 70; }

 private:
  ValidationOptions o_;
  std::shared_ptr<CrossViewDataset> other_;
};

const Registration<HookFamily, ValidationOptions> kValidation(kValidationSchema,
                                                              [](const ValidationOptions& o, BuildContext&) {
                                                                return std::make_shared<ValidationHook>(o);
                                                              });

}  // namespace
}  // namespace dul
