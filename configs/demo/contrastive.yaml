# The field's standard cross-view retrieval model on the demo's world, as the method's baseline
# (Sample4Geo's recipe, experiments/contrastive_task.h): one ResNet-18 shared by UAV and
# satellite images, from the same stand-in start as the method's prompt encoder, symmetric
# InfoNCE with label smoothing 0.1 and a learned temperature. Everything else is the method's
# (train.yaml): the training pairs, their augmentations, the steps (8 epochs of 1,440 pairs in
# batches of 16: 720) and the schedule. `dul demo` trains it and sets its row beside the method.
_base_: train.yaml
task: contrastive
run:
  name: demo_contrastive
model:
  prompt_encoder: {trainable: true}
optim:
  type: adamw
  lr: 3.0e-4        # Sample4Geo fine-tunes at 1e-4 from ImageNet; our stand-in start is weaker
  weight_decay: 1.0e-2
contrastive:
  label_smoothing: 0.1
  temperature: 0.07
train:
  log_grad_norms: false
hooks:
  - lr_schedule
  - {type: checkpoint, every_epochs: 1, every_steps: 0, keep_last: 1}
  - {type: logger, every_steps: 20}
  - timing
