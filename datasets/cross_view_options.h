// torch-free options
#pragma once

#include <string>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "datasets/transforms.h"

namespace dul {

// caption: one tensor named "caption" for every image (one generic sentence for the dataset).
enum class TextPromptKey { Place, Image, Caption };
inline const EnumTable<TextPromptKey>& enum_table(TextPromptKey) {
  static const EnumTable<TextPromptKey> t = {
      {"place", TextPromptKey::Place}, {"image", TextPromptKey::Image}, {"caption", TextPromptKey::Caption}};
  return t;
}

enum class BadSamplePolicy { Error, Skip };
inline const EnumTable<BadSamplePolicy>& enum_table(BadSamplePolicy) {
  static const EnumTable<BadSamplePolicy> t = {{"error", BadSamplePolicy::Error}, {"skip", BadSamplePolicy::Skip}};
  return t;
}

struct CrossViewOptions {
  std::string root;                // the benchmark's root folder
  std::string prompts_root;        // "" : no visual prompts
  bool prompts_per_image = false;  // each image's own prompt, <place>/<image stem>.png (render.per_image)
  std::string priors_root;         // "" : no precomputed priors
  BadSamplePolicy on_bad_sample = BadSamplePolicy::Error;
  int64_t val_places = 0;    // training places held out as the validation set
  std::string text_prompts;  // "" : visual prompts; else the text-prompt ablation's token file
  TextPromptKey text_prompt_key = TextPromptKey::Place;
  TransformOptions transform;

  template <class V>
  void visit(V& v) {
    v("root", root, "the benchmark's root folder (official layout)");
    v("prompts_root", prompts_root, "root of the visual prompts (orthophotos); empty: none");
    v("prompts_per_image", prompts_per_image,
      "read each UAV image's own prompt, prompts_root/[altitude/]<place>/<image stem>.png (dul render-dataset with "
      "render.per_image); false: the place's");
    v("priors_root", priors_root, "root of the precomputed priors, mirroring the image tree; empty: none");
    v("on_bad_sample", on_bad_sample, "error: stop at an unreadable or inconsistent sample; skip: count and drop it");
    v("val_places", val_places,
      "hold this many training places out (evenly spaced in label order) as the validation set: not trained on, "
      "scored by the validation hook and dul select-t");
    v("text_prompts", text_prompts,
      "text-prompt ablation: safetensors of CLIP tokens per place or image, read in place of the visual prompts");
    v("text_prompt_key", text_prompt_key,
      "text_prompts names: place (place id), image (image path relative to root) or caption (one tensor 'caption' for "
      "every image)");
    v("transform", transform, "per-view resize, augmentation and normalisation");
  }
  void validate() const {
    require(!root.empty(), "root", "must name the dataset's root folder");
    require(val_places >= 0, "val_places", "must be >= 0");
  }
};

}  // namespace dul
