#include "retrieval/descriptors.h"

#include <fstream>

#include <torch/torch.h>

#include "core/formats/npy.h"
#include "core/io/atomic_file.h"
#include "core/runtime/parallel.h"
#include "core/runtime/progress.h"
#include "core/train/signals.h"
#include "datasets/image_turns.h"
#include "retrieval/scoring.h"

namespace dul {

torch::Tensor apply_readout(const torch::Tensor& z, const DescriptorOptions& o) {
  namespace F = torch::nn::functional;
  switch (o.readout) {
    case Readout::Flatten:
      return z.flatten(1);
    case Readout::AvgPool:
      return F::adaptive_avg_pool2d(z, F::AdaptiveAvgPool2dFuncOptions({o.pool_size, o.pool_size})).flatten(1);
    case Readout::Gem: {
      // Generalised mean over each cell, of |z| (latents are signed), keeping the sign of the mean.
      const torch::Tensor sign =
          torch::sign(F::adaptive_avg_pool2d(z, F::AdaptiveAvgPool2dFuncOptions({o.pool_size, o.pool_size})));
      const torch::Tensor g = F::adaptive_avg_pool2d(z.abs().clamp_min(1e-6).pow(o.gem_p),
                                                     F::AdaptiveAvgPool2dFuncOptions({o.pool_size, o.pool_size}))
                                  .pow(1.0 / o.gem_p);
      return (sign * g).flatten(1);
    }
  }
  return z.flatten(1);
}

namespace {

// Loads a batch of samples in parallel, in order.
template <class Item, class Sample, class Read>
std::vector<Sample> load_batch(const std::vector<Item>& items, size_t begin, size_t end, int workers, Read read) {
  std::vector<std::optional<Sample>> slots(end - begin);
  parallel_for(static_cast<int64_t>(end - begin), workers,
               [&](int64_t k) { slots[static_cast<size_t>(k)] = read(items[begin + static_cast<size_t>(k)]); });
  std::vector<Sample> out;
  for (auto& s : slots) {
    if (!s) throw Error("descriptors: a sample could not be read (on_bad_sample: skip does not apply to evaluation)");
    out.push_back(std::move(*s));
  }
  return out;
}

torch::Device device_of(DiffusionUavLoc& m) { return m->parameters().front().device(); }

DroneBatch flipped(const DroneBatch& b) {
  DroneBatch f = b;  // the prompt is the place's and stays
  f.image = b.image.flip({3});
  f.priors = b.priors.flip({3});
  return f;
}

// The shared loop: batches of `items` read in parallel, described, normalised, concatenated.
template <class Item, class Sample, class Read, class Describe>
DescriptorSet describe_all(const std::vector<Item>& items, const DescriptorOptions& o, const std::string& what,
                           int64_t variants, Read read, Describe describe) {
  DescriptorSet out;
  out.variants = variants;
  torch::NoGradGuard ng;
  std::vector<torch::Tensor> chunks;
  Progress bar(what, static_cast<int64_t>(items.size()), {10.0, 0.2, 24, "img"});
  for (size_t b = 0; b < items.size(); b += static_cast<size_t>(o.batch_size)) {
    throw_if_stopped(what);
    const size_t e = std::min(items.size(), b + static_cast<size_t>(o.batch_size));
    const auto batch = collate(load_batch<Item, Sample>(items, b, e, o.workers, read));
    chunks.push_back(l2_normalize(describe(batch)).to(torch::kCPU));
    for (size_t i = b; i < e; ++i) {
      out.labels.push_back(items[i].label);
      out.paths.push_back(items[i].image);
    }
    bar.advance(static_cast<int64_t>(e - b));
  }
  bar.finish();
  out.descriptors = chunks.empty() ? torch::zeros({0, 0}) : torch::cat(chunks);
  return out;
}

}  // namespace

ModelDescriber::ModelDescriber(DiffusionUavLoc model, DescriptorOptions o, InputAblation ablate)
    : model_(std::move(model)), o_(o), device_(device_of(model_)), ablate_(ablate) {
  model_->eval();
}

torch::Tensor ModelDescriber::drone(const DroneBatch& b) {
  auto blank = [](const torch::Tensor& x, bool on) { return on ? torch::zeros_like(x) : x; };
  const torch::Tensor uav = blank(b.image, ablate_ == InputAblation::Uav);
  const torch::Tensor prompt = blank(b.prompt, ablate_ == InputAblation::Prompt);
  const torch::Tensor mask = blank(b.prior_mask, ablate_ == InputAblation::Priors);
  return apply_readout(
      model_->predict_latent(uav.to(device_), prompt.to(device_), b.priors.to(device_), mask.to(device_), o_.t_star),
      o_);
}

torch::Tensor ModelDescriber::satellite(const SatelliteBatch& b) {
  if (o_.satellite_turns <= 1) return apply_readout(model_->satellite_latent(b.image.to(device_)), o_);
  std::vector<torch::Tensor> v;
  for (double a : turn_angles(o_.satellite_turns))
    v.push_back(apply_readout(model_->satellite_latent(turn_images(b.image, a).to(device_)), o_));
  return torch::stack(v, 1).flatten(0, 1);  // item-major
}

DescriptorSet drone_descriptors(Describer& d, const SampleReader& reader, const std::vector<DroneItem>& items,
                                const DescriptorOptions& o, const std::string& what) {
  return describe_all<DroneItem, DroneSample>(
      items, o, what, d.drone_variants(), [&](const DroneItem& it) { return reader.drone(it, 0, false); },
      [&](const DroneBatch& b) {
        torch::Tensor x = d.drone(b);
        return o.flip_tta ? l2_normalize(x) + l2_normalize(d.drone(flipped(b))) : x;
      });
}

DescriptorSet satellite_descriptors(Describer& d, const SampleReader& reader, const std::vector<SatelliteItem>& items,
                                    const DescriptorOptions& o, const std::string& what) {
  return describe_all<SatelliteItem, SatelliteSample>(
      items, o, what, d.satellite_variants(), [&](const SatelliteItem& it) { return reader.satellite(it, 0, false); },
      [&](const SatelliteBatch& b) {
        torch::Tensor x = d.satellite(b);
        if (!o.flip_tta) return x;
        SatelliteBatch f = b;
        f.image = b.image.flip({3});
        return l2_normalize(x) + l2_normalize(d.satellite(f));
      });
}

DescriptorSet drone_descriptors(DiffusionUavLoc& model, const SampleReader& reader, const std::vector<DroneItem>& items,
                                const DescriptorOptions& o, const std::string& what) {
  ModelDescriber d(model, o);
  return drone_descriptors(d, reader, items, o, what);
}

DescriptorSet satellite_descriptors(DiffusionUavLoc& model, const SampleReader& reader,
                                    const std::vector<SatelliteItem>& items, const DescriptorOptions& o,
                                    const std::string& what) {
  ModelDescriber d(model, o);
  return satellite_descriptors(d, reader, items, o, what);
}

torch::Tensor DescriptorSet::rows_of(const std::vector<int64_t>& items) const {
  std::vector<int64_t> rows;
  rows.reserve(items.size() * static_cast<size_t>(variants));
  for (int64_t i : items)
    for (int64_t v = 0; v < variants; ++v) rows.push_back(i * variants + v);
  return torch::tensor(rows, torch::kLong);
}

void write_descriptor_set(const std::string& prefix, const DescriptorSet& s) {
  if (s.variants != 1)
    throw Error("write_descriptor_set: " + std::to_string(s.variants) + " descriptors per item; the files hold one");
  const torch::Tensor d = s.descriptors.to(torch::kFloat).contiguous();
  write_npy_f32(prefix + ".npy", d.data_ptr<float>(), {d.size(0), d.dim() > 1 ? d.size(1) : 0});
  write_npy_i64(prefix + "_labels.npy", s.labels.data(), {static_cast<int64_t>(s.labels.size())});
  std::string paths;
  for (const auto& p : s.paths) paths += p + "\n";
  write_file_atomic(prefix + "_paths.txt", paths);
}

}  // namespace dul
