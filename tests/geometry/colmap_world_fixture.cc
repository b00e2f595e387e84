#include "tests/geometry/colmap_world_fixture.h"

#include "core/config/loader.h"

namespace dul::test {

synth::SynthOptions write_colmap_world(const std::string& root, int views) {
  auto w = parse_options<synth::SynthOptions>(load_config("builtin:configs/synth/tiny.yaml"), "");
  w.train_places = 1;
  w.test_places = 1;
  w.distractor_places = 0;
  w.drone_size = 256;
  w.azimuth_steps = views;
  w.altitudes_m = {100};
  w.pitches_deg = {50};
  w.supersample = 2;
  w.scene.cell_m = 0.25;
  w.jpeg_quality = 97;
  synth::write_world(w, root);
  return w;
}

}  // namespace dul::test
