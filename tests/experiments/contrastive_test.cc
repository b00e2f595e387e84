// The field's standard model as the method's baseline (experiments/contrastive_task.h): a task of
// the same loop, configured by `task: contrastive`, checkpointed and loaded as a describer.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/registry/build_context.h"
#include "core/train/signals.h"
#include "datasets/cross_view_dataset.h"
#include "experiments/contrastive_task.h"
#include "experiments/trainer.h"
#include "retrieval/dataset_eval.h"
#include "tests/experiments/train_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

TEST(Contrastive, TrainsOnTheLoopResumesAndDescribesBothViews) {
  test::TempDir d;
  test::write_text(d.file("t.yaml"), test::tiny_train_config(d.file("runs")) + "task: contrastive\n");
  clear_stop_request();
  const ResolvedConfig rc = resolve_experiment(d.file("t.yaml"), {"train.epochs=3"});
  const TrainResult r = run_training(rc, TrainInvocation{d.file("t.yaml"), {"train.epochs=3"}, "test", ""});
  ASSERT_TRUE(r.completed);
  EXPECT_EQ(r.state.step, 18);
  // Its metrics carry the loss and the learned temperature.
  const std::string metrics = test::read_text(r.run_dir + "/metrics.jsonl");
  EXPECT_NE(metrics.find("infonce"), std::string::npos);
  EXPECT_NE(metrics.find("temperature"), std::string::npos);
  // A finished run resumes to itself; its checkpoint loads as a describer of both views.
  const TrainResult again = run_training(rc, TrainInvocation{d.file("t.yaml"), {"train.epochs=3"}, "test", "auto"});
  EXPECT_EQ(again.run_dir, r.run_dir);
  auto describer = load_contrastive_describer(rc.config, r.run_dir);
  BuildContext ctx;
  auto data = build_component<DatasetFamily>(rc.config.data, ctx);
  const DatasetEvalResult res =
      score_sets(extract_sets(*describer, *data, data->eval_sets(), rc.config.eval), rc.config.eval);
  const auto& set = res.sets.front();
  EXPECT_GT(set.drone.descriptors.size(1), 0);  // the encoder's pooled feature, one space for both views
  EXPECT_EQ(set.drone.descriptors.size(1), set.satellite.descriptors.size(1));
  EXPECT_GE(res.flat().at("drone->satellite/R@1"), 0.0);
  // The method's checkpoint is not one.
  EXPECT_THROW(load_contrastive_describer(rc.config, d.path()), Error);
}

}  // namespace
}  // namespace dul
