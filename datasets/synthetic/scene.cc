#include "datasets/synthetic/scene.h"

#include <algorithm>
#include <cmath>

#include "core/runtime/rng.h"

namespace dul::synth {

const char* label_name(uint8_t label) {
  switch (label) {
    case kGround:
      return "ground";
    case kRoad:
      return "road";
    case kWall:
      return "wall";
    case kRoof:
      return "roof";
    case kTree:
      return "tree";
    case kWater:
      return "water";
    default:
      return "void";
  }
}

void SceneOptions::validate() const {
  require(extent_m >= 20, "extent_m", "must be >= 20 m, got {}", extent_m);
  require(cell_m > 0 && cell_m <= 2, "cell_m", "must lie in (0, 2] m, got {}", cell_m);
  require(min_buildings >= 0 && max_buildings >= min_buildings, "max_buildings", "must be >= min_buildings >= 0");
  require(tree_density >= 0, "tree_density", "must be >= 0");
  require(water_probability >= 0 && water_probability <= 1, "water_probability", "must lie in [0, 1]");
  require(plaza_probability >= 0 && plaza_probability <= 1, "plaza_probability", "must lie in [0, 1]");
  require(roof_styles >= 1 && facade_styles >= 1, "roof_styles", "palettes need at least one style");
}

uint64_t mix_seed(uint64_t a, uint64_t b) { return splitmix64(a ^ (splitmix64(b) + 0x9e3779b97f4a7c15ULL)); }

namespace {

cv::Vec3f clamp01(cv::Vec3f c) {
  for (int k = 0; k < 3; ++k) c[k] = std::clamp(c[k], 0.0f, 1.0f);
  return c;
}

cv::Vec3f jitter(const cv::Vec3f& c, float amount, Rng& rng) {
  return clamp01(c + cv::Vec3f(static_cast<float>(rng.uniform(-amount, amount)),
                               static_cast<float>(rng.uniform(-amount, amount)),
                               static_cast<float>(rng.uniform(-amount, amount))));
}

// Local coordinates of (x, y) in a building's rotated frame.
void to_local(const Building& b, double x, double y, double& u, double& v) {
  const double dx = x - b.cx, dy = y - b.cy, c = std::cos(b.angle), s = std::sin(b.angle);
  u = c * dx + s * dy;
  v = -s * dx + c * dy;
}

bool in_footprint(const Building& b, double u, double v) {
  const double a = b.half_a, w = b.half_b;
  if (std::abs(u) > a || std::abs(v) > w) return false;
  switch (b.shape) {
    case Footprint::Box:
      return true;
    case Footprint::L:
      return !(u > 0.1 * a && v > 0.0 * w);  // one quadrant removed
    case Footprint::U:
      return !(std::abs(u) < 0.45 * a && v > -0.1 * w);  // courtyard open on one side
  }
  return true;
}

const cv::Vec3f kGrass(0.22f, 0.40f, 0.16f), kSoil(0.42f, 0.34f, 0.24f), kAsphalt(0.27f, 0.27f, 0.29f),
    kPaving(0.62f, 0.60f, 0.56f), kWaterColor(0.10f, 0.22f, 0.33f), kCanopy(0.12f, 0.30f, 0.10f);

}  // namespace

Palette make_palette(const SceneOptions& opts, uint64_t world_seed) {
  Rng rng(mix_seed(world_seed, 0x9a1e77e));
  Palette p;
  static const cv::Vec3f roof_bases[] = {{0.55f, 0.25f, 0.20f}, {0.35f, 0.35f, 0.38f}, {0.70f, 0.70f, 0.68f},
                                         {0.25f, 0.30f, 0.40f}, {0.50f, 0.45f, 0.35f}, {0.20f, 0.35f, 0.30f},
                                         {0.78f, 0.55f, 0.35f}, {0.15f, 0.15f, 0.17f}};
  for (int k = 0; k < opts.roof_styles; ++k) {
    RoofStyle s;
    s.color = jitter(roof_bases[k % 8], 0.06f, rng);
    s.pattern = k % 5;
    s.scale = static_cast<float>(rng.uniform(0.8, 1.6));
    p.roofs.push_back(s);
  }
  static const cv::Vec3f wall_bases[] = {{0.80f, 0.76f, 0.68f}, {0.60f, 0.38f, 0.30f}, {0.55f, 0.57f, 0.60f},
                                         {0.85f, 0.82f, 0.75f}, {0.45f, 0.42f, 0.40f}, {0.70f, 0.62f, 0.45f}};
  for (int k = 0; k < opts.facade_styles; ++k) {
    FacadeStyle f;
    f.wall = jitter(wall_bases[k % 6], 0.05f, rng);
    f.window = jitter(cv::Vec3f(0.16f, 0.22f, 0.30f), 0.05f, rng);
    f.window_spacing = static_cast<float>(rng.uniform(2.4, 4.0));
    f.floor_height = static_cast<float>(rng.uniform(3.0, 3.6));
    p.facades.push_back(f);
  }
  return p;
}

cv::Vec3f Scene::far_albedo(double x, double y, uint8_t* lab) const {
  // Fields of grass and soil with a sparse road grid, so oblique views that see past the
  // detailed area still see plausible ground.
  const double period = 140.0, half_road = 4.0;
  const double mx = std::fmod(std::abs(x - extent / 2) + period / 2, period),
               my = std::fmod(std::abs(y - extent / 2) + period / 2, period);
  if (mx < half_road || my < half_road) {
    if (lab) *lab = kRoad;
    return kAsphalt * (0.9f + 0.2f * value_noise(x * 0.5, y * 0.5, seed + 5));
  }
  if (lab) *lab = kGround;
  const float field = fbm(x / 40.0, y / 40.0, seed + 11, 2);
  const float fine = value_noise(x * 0.7, y * 0.7, seed + 13);
  cv::Vec3f c = field > 0.55f ? kSoil : kGrass;
  return c * (0.85f + 0.3f * fine);
}

cv::Vec3f Scene::facade(int b, double s, double z) const {
  const FacadeStyle& f = palette.facades[static_cast<size_t>(buildings[static_cast<size_t>(b)].facade_style)];
  const double floor_pos = std::fmod(z, f.floor_height) / f.floor_height;
  const double col = std::fmod(std::abs(s), f.window_spacing) / f.window_spacing;
  const bool window = z > f.floor_height * 0.9 && floor_pos > 0.3 && floor_pos < 0.75 && col > 0.2 && col < 0.75;
  return window ? f.window : f.wall;
}

Scene generate_scene(const SceneOptions& opts, const Palette& palette, uint64_t seed) {
  Scene sc;
  sc.seed = seed;
  sc.cell = opts.cell_m;
  sc.n = static_cast<int>(std::lround(opts.extent_m / opts.cell_m));
  sc.extent = sc.n * sc.cell;
  sc.palette = palette;
  const size_t cells = static_cast<size_t>(sc.n) * sc.n;
  sc.height.assign(cells, 0.0f);
  sc.label.assign(cells, kGround);
  sc.albedo.assign(cells, kGrass);
  sc.normal.assign(cells, cv::Vec3f(0, 0, 1));
  sc.owner.assign(cells, -1);
  Rng rng(seed);
  const double E = sc.extent, c0 = E / 2;
  auto center_of = [&](int i, int j, double& x, double& y) {
    x = (i + 0.5) * sc.cell;
    y = (j + 0.5) * sc.cell;
  };

  // Ground: grass and soil patches.
  for (int j = 0; j < sc.n; ++j)
    for (int i = 0; i < sc.n; ++i) {
      double x, y;
      center_of(i, j, x, y);
      const float patch = fbm(x / 25.0, y / 25.0, seed + 1, 3), fine = value_noise(x * 1.3, y * 1.3, seed + 2);
      cv::Vec3f g = patch > 0.62f ? kSoil : kGrass;
      sc.albedo[sc.idx(i, j)] = g * (0.8f + 0.35f * fine);
    }

  // The target building: centred, larger than most.
  const double target_r = 0.14 * E;
  auto random_building = [&](double cx, double cy, bool target) {
    Building b;
    b.cx = cx;
    b.cy = cy;
    b.angle = rng.uniform(0, M_PI);
    const double scale = target ? rng.uniform(0.09, 0.13) * E : rng.uniform(0.035, 0.08) * E;
    b.half_a = scale;
    b.half_b = scale * rng.uniform(0.45, 0.9);
    const int shape = rng.range(0, target ? 2 : 1);
    b.shape = shape == 0 ? Footprint::Box : (shape == 1 ? Footprint::L : Footprint::U);
    b.roof = (b.shape == Footprint::Box && rng.uniform(0, 1) < 0.4) ? Roof::Gable : Roof::Flat;
    b.height = target ? rng.uniform(14, 36) : rng.uniform(6, 24);
    b.ridge = b.roof == Roof::Gable ? rng.uniform(2.0, 0.5 * b.half_b) : 0.0;
    b.roof_style = rng.range(0, static_cast<int>(palette.roofs.size()) - 1);
    b.facade_style = rng.range(0, static_cast<int>(palette.facades.size()) - 1);
    return b;
  };
  std::vector<Building> buildings;
  buildings.push_back(random_building(c0 + rng.uniform(-2, 2), c0 + rng.uniform(-2, 2), true));

  // Roads: straight, clear of the target.
  struct Road {
    double px, py, dx, dy, half_w;
  };
  std::vector<Road> roads;
  const int n_roads = rng.range(1, 3);
  for (int r = 0; r < n_roads; ++r) {
    const double ang = rng.uniform(0, M_PI);
    const double dx = std::cos(ang), dy = std::sin(ang), half_w = rng.uniform(3.0, 5.5);
    const double off = (rng.uniform(0, 1) < 0.5 ? -1 : 1) * rng.uniform(target_r + half_w + 4, 0.45 * E);
    roads.push_back({c0 - dy * off, c0 + dx * off, dx, dy, half_w});
  }
  // Water: a pond or a meandering river band, away from the target.
  const bool water = rng.uniform(0, 1) < opts.water_probability;
  const bool river = water && rng.uniform(0, 1) < 0.4;
  double wx = 0, wy = 0, wa = 0, wb = 0, wang = 0;
  if (water) {
    const double ang = rng.uniform(0, 2 * M_PI), dist = rng.uniform(target_r + 18, 0.42 * E);
    wx = c0 + std::cos(ang) * dist;
    wy = c0 + std::sin(ang) * dist;
    wa = rng.uniform(8, 18);
    wb = wa * rng.uniform(0.5, 0.9);
    wang = rng.uniform(0, M_PI);
  }
  const bool plaza = rng.uniform(0, 1) < opts.plaza_probability;
  const double plaza_half = buildings[0].half_a + rng.uniform(4, 9);

  for (int j = 0; j < sc.n; ++j)
    for (int i = 0; i < sc.n; ++i) {
      double x, y;
      center_of(i, j, x, y);
      const size_t k = sc.idx(i, j);
      if (plaza && std::abs(x - buildings[0].cx) < plaza_half && std::abs(y - buildings[0].cy) < plaza_half) {
        const bool joint = std::fmod(x, 2.0) < 0.12 || std::fmod(y, 2.0) < 0.12;
        sc.label[k] = kGround;
        sc.albedo[k] = kPaving * (joint ? 0.8f : 0.95f + 0.1f * value_noise(x * 2, y * 2, seed + 3));
      }
      for (const Road& r : roads) {
        const double rx = x - r.px, ry = y - r.py;
        const double across = -r.dy * rx + r.dx * ry, along = r.dx * rx + r.dy * ry;
        if (std::abs(across) < r.half_w) {
          sc.label[k] = kRoad;
          const bool marking = std::abs(across) < 0.15 && std::fmod(std::abs(along), 6.0) < 3.0;
          sc.albedo[k] = marking ? cv::Vec3f(0.85f, 0.85f, 0.8f)
                                 : kAsphalt * (0.9f + 0.2f * value_noise(x * 0.8, y * 0.8, seed + 4));
        }
      }
      if (water) {
        bool wet;
        if (river) {
          const double dx = x - wx, dy = y - wy, ca = std::cos(wang), sa = std::sin(wang);
          const double along = ca * dx + sa * dy, across = -sa * dx + ca * dy;
          wet = std::abs(across - 6 * std::sin(along / 15.0)) < wb * 0.5;
        } else {
          const double dx = x - wx, dy = y - wy, ca = std::cos(wang), sa = std::sin(wang);
          const double u = (ca * dx + sa * dy) / wa, v = (-sa * dx + ca * dy) / wb;
          wet = u * u + v * v < 1.0;
        }
        if (wet) {
          sc.label[k] = kWater;
          sc.albedo[k] = kWaterColor * (0.9f + 0.2f * value_noise(x * 0.4, y * 0.4, seed + 6));
        }
      }
    }

  // Other buildings: rejection sampling against roads, water and each other.
  const int n_other = rng.range(opts.min_buildings, opts.max_buildings);
  auto footprint_free = [&](const Building& b) {
    const double r = std::hypot(b.half_a, b.half_b) + 2.0;
    const int i0 = std::max(0, static_cast<int>((b.cx - r) / sc.cell)),
              i1 = std::min(sc.n - 1, static_cast<int>((b.cx + r) / sc.cell));
    const int j0 = std::max(0, static_cast<int>((b.cy - r) / sc.cell)),
              j1 = std::min(sc.n - 1, static_cast<int>((b.cy + r) / sc.cell));
    if (b.cx - b.half_a < 2 || b.cy - b.half_a < 2 || b.cx + b.half_a > E - 2 || b.cy + b.half_a > E - 2) return false;
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        double x, y, u, v;
        center_of(i, j, x, y);
        to_local(b, x, y, u, v);
        // a 2 m margin around the footprint must be free too
        Building grown = b;
        grown.half_a += 2;
        grown.half_b += 2;
        if (!in_footprint(grown, u, v)) continue;
        const size_t k = sc.idx(i, j);
        if (sc.label[k] == kRoad || sc.label[k] == kWater) return false;
        for (const Building& o : buildings) {
          double ou, ov;
          to_local(o, x, y, ou, ov);
          if (in_footprint(o, ou, ov)) return false;
        }
      }
    return true;
  };
  for (int b = 0, tries = 0; b < n_other && tries < 200; ++tries) {
    Building cand = random_building(rng.uniform(0.08, 0.92) * E, rng.uniform(0.08, 0.92) * E, false);
    if (!footprint_free(cand)) continue;
    buildings.push_back(cand);
    ++b;
  }

  // Rasterise the buildings.
  for (size_t bi = 0; bi < buildings.size(); ++bi) {
    const Building& b = buildings[bi];
    const RoofStyle& rs = palette.roofs[static_cast<size_t>(b.roof_style)];
    const double r = std::hypot(b.half_a, b.half_b) + 1.0;
    const int i0 = std::max(0, static_cast<int>((b.cx - r) / sc.cell)),
              i1 = std::min(sc.n - 1, static_cast<int>((b.cx + r) / sc.cell));
    const int j0 = std::max(0, static_cast<int>((b.cy - r) / sc.cell)),
              j1 = std::min(sc.n - 1, static_cast<int>((b.cy + r) / sc.cell));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        double x, y, u, v;
        center_of(i, j, x, y);
        to_local(b, x, y, u, v);
        if (!in_footprint(b, u, v)) continue;
        const size_t k = sc.idx(i, j);
        double h = b.height;
        cv::Vec3f n(0, 0, 1);
        if (b.roof == Roof::Gable) {
          const double t = 1.0 - std::abs(v) / b.half_b;
          h += b.ridge * t;
          // slope across the ridge, in world coordinates
          const double slope = b.ridge / b.half_b * (v > 0 ? -1 : 1);
          const double nx = -slope * -std::sin(b.angle), ny = -slope * std::cos(b.angle);
          cv::Vec3f nn(static_cast<float>(nx), static_cast<float>(ny), 1.0f);
          n = nn / static_cast<float>(cv::norm(nn));
        }
        // Roof texture in the building's own frame, so it turns with the building.
        float tex = 1.0f;
        const double su = u / rs.scale, sv = v / rs.scale;
        switch (rs.pattern) {
          case 1:
            tex = std::fmod(std::abs(su), 1.5) < 0.75 ? 1.0f : 0.82f;
            break;
          case 2:
            tex = (std::fmod(std::abs(su), 0.8) < 0.1 || std::fmod(std::abs(sv), 0.5) < 0.08) ? 0.75f : 1.0f;
            break;
          case 3:
            tex = (std::fmod(std::abs(su), 2.2) < 1.8 && std::fmod(std::abs(sv), 1.4) < 1.1) ? 0.55f : 1.05f;
            break;
          case 4:
            tex = 0.8f + 0.4f * value_noise(x * 3, y * 3, seed + 7);
            break;
          default:
            tex = 0.95f + 0.1f * value_noise(x * 0.5, y * 0.5, seed + 8);
            break;
        }
        // A parapet rim on flat roofs.
        const bool rim = b.roof == Roof::Flat && (std::abs(u) > b.half_a - 0.6 || std::abs(v) > b.half_b - 0.6);
        sc.height[k] = static_cast<float>(h + (rim ? 0.5 : 0.0));
        sc.label[k] = kRoof;
        sc.albedo[k] = clamp01(rs.color * (rim ? 0.8f : tex));
        sc.normal[k] = n;
        sc.owner[k] = static_cast<int16_t>(bi);
      }
    // Rooftop units on flat roofs: small boxes that break symmetry.
    if (b.roof == Roof::Flat) {
      const int units = rng.range(0, 3);
      for (int q = 0; q < units; ++q) {
        const double uu = rng.uniform(-0.6, 0.6) * b.half_a, vv = rng.uniform(-0.6, 0.6) * b.half_b;
        const double hw = rng.uniform(1.0, 2.5), hh = rng.uniform(1.0, 3.0);
        for (int j = j0; j <= j1; ++j)
          for (int i = i0; i <= i1; ++i) {
            double x, y, u, v;
            center_of(i, j, x, y);
            to_local(b, x, y, u, v);
            if (std::abs(u - uu) < hw && std::abs(v - vv) < hw && in_footprint(b, u, v)) {
              const size_t k = sc.idx(i, j);
              sc.height[k] = static_cast<float>(b.height + hh);
              sc.albedo[k] = cv::Vec3f(0.6f, 0.6f, 0.62f);
            }
          }
      }
    }
  }

  // Trees: domes on free ground, away from roads and each other.
  const double free_area = E * E / 100.0;
  const int candidates = static_cast<int>(opts.tree_density * free_area * 0.25);
  std::vector<std::array<double, 3>> trees;
  for (int t = 0; t < candidates; ++t) {
    const double x = rng.uniform(0, E), y = rng.uniform(0, E), r = rng.uniform(1.8, 4.0);
    const int i = static_cast<int>(x / sc.cell), j = static_cast<int>(y / sc.cell);
    const size_t k = sc.idx(i, j);
    if (sc.label[k] != kGround || sc.owner[k] >= 0) continue;
    bool clear = true;
    for (const auto& o : trees)
      if (std::hypot(o[0] - x, o[1] - y) < o[2] + r) clear = false;
    if (!clear) continue;
    const double h = rng.uniform(5, 11);
    const float tint = static_cast<float>(rng.uniform(0.8, 1.2));
    bool ok = true;
    const int rr = static_cast<int>(std::ceil(r / sc.cell));
    for (int dj = -rr; dj <= rr && ok; ++dj)
      for (int di = -rr; di <= rr; ++di) {
        if (!sc.inside(i + di, j + dj)) continue;
        const size_t kk = sc.idx(i + di, j + dj);
        if (std::hypot(di * sc.cell, dj * sc.cell) <= r && (sc.owner[kk] >= 0 || sc.label[kk] == kWater)) ok = false;
      }
    if (!ok) continue;
    trees.push_back({x, y, r});
    for (int dj = -rr; dj <= rr; ++dj)
      for (int di = -rr; di <= rr; ++di) {
        if (!sc.inside(i + di, j + dj)) continue;
        double cx, cy;
        center_of(i + di, j + dj, cx, cy);
        const double d = std::hypot(cx - x, cy - y);
        if (d > r) continue;
        const size_t kk = sc.idx(i + di, j + dj);
        const double q = d / r;
        const float hh = static_cast<float>(h * (0.55 + 0.45 * std::sqrt(std::max(0.0, 1 - q * q))));
        if (hh <= sc.height[kk]) continue;
        sc.height[kk] = hh;
        sc.label[kk] = kTree;
        sc.albedo[kk] = clamp01(kCanopy * tint * (0.75f + 0.5f * value_noise(cx * 1.5, cy * 1.5, seed + 9)));
        cv::Vec3f n(static_cast<float>((cx - x) / r), static_cast<float>((cy - y) / r), 1.0f);
        sc.normal[kk] = n / static_cast<float>(cv::norm(n));
      }
  }

  sc.buildings = std::move(buildings);
  sc.max_height = *std::max_element(sc.height.begin(), sc.height.end());
  return sc;
}

}  // namespace dul::synth
