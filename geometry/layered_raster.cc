#include "geometry/layered_raster.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <unordered_set>

#include <opencv2/imgproc.hpp>

namespace dul {

ResolutionEstimate estimate_resolution(const std::vector<Eigen::Vector2f>& uv, double extent_u, double extent_v,
                                       const RasterOptions& o) {
  ResolutionEstimate e;
  e.ground_points = static_cast<int64_t>(uv.size());
  if (uv.size() >= 2) {
    // Coverage: occupied cells of a grid whose cell is a few times the mean point spacing.
    float u0 = uv[0][0], u1 = u0, v0 = uv[0][1], v1 = v0;
    for (const auto& p : uv) {
      u0 = std::min(u0, p[0]);
      u1 = std::max(u1, p[0]);
      v0 = std::min(v0, p[1]);
      v1 = std::max(v1, p[1]);
    }
    const double box = std::max(1e-6, static_cast<double>(u1 - u0) * (v1 - v0));
    const double cell = std::max(1e-3, 3.0 * std::sqrt(box / uv.size()));
    std::unordered_set<int64_t> occupied;
    for (const auto& p : uv)
      occupied.insert(static_cast<int64_t>(std::floor((p[0] - u0) / cell)) * 1000003 +
                      static_cast<int64_t>(std::floor((p[1] - v0) / cell)));
    e.area_m2 = occupied.size() * cell * cell;
    e.r_formula = std::sqrt(e.area_m2 / (static_cast<double>(uv.size()) / o.points_per_pixel));
  } else {
    e.r_formula = o.max_resolution_m;
  }
  e.r = e.r_formula;
  if (e.r < o.min_resolution_m) e.r = o.min_resolution_m, e.clipped_min = true;
  if (e.r > o.max_resolution_m) e.r = o.max_resolution_m, e.clipped_max = true;
  const double pixels = (extent_u / e.r) * (extent_v / e.r);
  if (pixels > static_cast<double>(o.max_pixels)) {
    e.r = std::sqrt(extent_u * extent_v / static_cast<double>(o.max_pixels));
    e.clipped_pixels = true;
  }
  return e;
}

OrthoGrid make_grid(double cu, double cv_, double extent_u, double extent_v, double res_m, int supersample) {
  OrthoGrid g;
  g.center_u = cu;
  g.center_v = cv_;
  g.res_m = res_m;
  g.width = std::max(1, static_cast<int>(std::floor(extent_u / res_m)));
  g.height = std::max(1, static_cast<int>(std::floor(extent_v / res_m)));
  g.supersample = supersample;
  return g;
}

void push_pull_fill(cv::Mat& img, const cv::Mat& valid) {
  const int64_t filled = cv::countNonZero(valid);
  if (filled == static_cast<int64_t>(valid.rows) * valid.cols || filled == 0) return;
  // Weighted 2x2 downsampling until the level has no hole, then fill upwards. Level 0 is `img`
  // itself (filled in place).
  cv::Mat w;
  valid.convertTo(w, CV_32F, 1.0 / 255.0);
  std::vector<cv::Mat> cols{img}, weights{w};
  for (int level = 0; level < 16; ++level) {
    const cv::Mat& c = cols.back();
    const cv::Mat& ww = weights.back();
    if (c.rows <= 1 && c.cols <= 1) break;
    if (cv::countNonZero(ww) == ww.rows * ww.cols) break;
    const int h = (c.rows + 1) / 2, wd = (c.cols + 1) / 2;
    cv::Mat nc(h, wd, CV_32FC3, cv::Scalar::all(0)), nw(h, wd, CV_32F, cv::Scalar(0));
    for (int r = 0; r < c.rows; ++r) {
      const auto* src = c.ptr<cv::Vec3f>(r);
      const float* a = ww.ptr<float>(r);
      auto* dst = nc.ptr<cv::Vec3f>(r / 2);
      float* dw = nw.ptr<float>(r / 2);
      for (int q = 0; q < c.cols; ++q) {
        if (a[q] <= 0) continue;
        dst[q / 2] += src[q] * a[q];
        dw[q / 2] += a[q];
      }
    }
    for (int r = 0; r < h; ++r) {
      auto* dst = nc.ptr<cv::Vec3f>(r);
      float* dw = nw.ptr<float>(r);
      for (int q = 0; q < wd; ++q)
        if (dw[q] > 0) {
          dst[q] /= dw[q];
          dw[q] = 1;
        }
    }
    cols.push_back(nc);
    weights.push_back(nw);
  }
  for (size_t l = cols.size() - 1; l > 0; --l) {
    cv::Mat& fine = cols[l - 1];
    cv::Mat& fw = weights[l - 1];
    const cv::Mat& coarse = cols[l];
    for (int r = 0; r < fine.rows; ++r) {
      auto* dst = fine.ptr<cv::Vec3f>(r);
      float* dw = fw.ptr<float>(r);
      const auto* src = coarse.ptr<cv::Vec3f>(r / 2);
      for (int q = 0; q < fine.cols; ++q)
        if (dw[q] <= 0) {
          dst[q] = src[q / 2];
          dw[q] = 1;
        }
    }
  }
}

namespace {

// exp() by table: the splat kernel over squared distance, the roof weight over height offset.
struct Lut {
  std::vector<float> v;
  float scale = 0, max_x = 0;
  template <class F>
  Lut(float max_x_, int n, F f) : v(static_cast<size_t>(n) + 1), scale(n / max_x_), max_x(max_x_) {
    for (int i = 0; i <= n; ++i) v[static_cast<size_t>(i)] = f(static_cast<float>(i) / scale);
  }
  // Clamped to [0, max_x]: a roof point splatting past the image edge meets pixels whose local
  // top height it did not raise (no point there: -1e30), and a negative index would read wild.
  float operator()(float x) const { return v[static_cast<size_t>(std::clamp(x, 0.0f, max_x) * scale + 0.5f)]; }
};

// A point on the fine grid, stored in row order: the passes below read these sequentially
// instead of gathering the cloud's arrays through an index (a cache miss per point and pass).
struct GridPoint {
  float x, y, h;
  uint8_t bgr[3];
  uint8_t ground;  // within the ground band
};

// Rows per band: a band's accumulators (about 40 bytes per pixel) stay in the cache, and a
// point near a band's edge is visited once more by its neighbour.
constexpr int kBandRows = 32;

// One band's accumulators, reused from band to band by the thread that owns them.
struct BandScratch {
  cv::Mat zmax, hmax;                                 // rows [a, b): the band and its margins
  std::vector<float> roof, roof_w, ground, ground_w;  // rows [y_lo, y_hi)
  std::vector<int> hits;
};

}  // namespace

LayerImages rasterize_layers(const std::vector<Eigen::Vector3f>& uvh, const std::vector<std::array<uint8_t, 3>>& rgb,
                             const OrthoGrid& grid, const RasterOptions& o, bool keep_layers) {
  const int W = grid.fine_width(), H = grid.fine_height();
  const double fr = grid.fine_res(), u0 = grid.u_min(), v1 = grid.v_max();
  const float b = static_cast<float>(o.ground_band_m), band = static_cast<float>(o.roof_band_m);
  const float tau = static_cast<float>(o.tau());
  const float R = static_cast<float>(o.splat_radius_px), sigma = std::max(0.5f, R / 2),
              inv2s2 = 1.0f / (2 * sigma * sigma);
  const int ri = static_cast<int>(std::ceil(R));
  const Lut kernel(R * R, 1024, [&](float d2) { return std::exp(-d2 * inv2s2); });
  const Lut roof_weight(band, 1024, [&](float dh) { return std::exp(-dh / tau); });
  LayerImages out;

  // Fine-grid positions, and the points sorted by row (counting sort).
  const size_t n = uvh.size();
  std::vector<int> row(n);
  std::vector<size_t> start(static_cast<size_t>(H) + 2, 0);
  for (size_t i = 0; i < n; ++i) {
    const float x = static_cast<float>((uvh[i][0] - u0) / fr), y = static_cast<float>((v1 - uvh[i][1]) / fr);
    const bool in = x >= -R && y >= -R && x < W + R && y < H + R;
    const bool kind = std::abs(uvh[i][2]) <= b || uvh[i][2] > b;
    row[i] = in && kind ? std::clamp(static_cast<int>(std::floor(y)), 0, H - 1) : -1;
    if (row[i] >= 0)
      ++start[static_cast<size_t>(row[i]) + 1];
    else
      ++out.dropped_points;
  }
  for (int y = 0; y < H; ++y) start[static_cast<size_t>(y) + 1] += start[static_cast<size_t>(y)];
  std::vector<GridPoint> pts(start[static_cast<size_t>(H)]);
  {
    std::vector<size_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < n; ++i) {
      if (row[i] < 0) continue;
      GridPoint& p = pts[fill[static_cast<size_t>(row[i])]++];
      p.x = static_cast<float>((uvh[i][0] - u0) / fr);
      p.y = static_cast<float>((v1 - uvh[i][1]) / fr);
      p.h = uvh[i][2];
      p.bgr[0] = rgb[i][2];
      p.bgr[1] = rgb[i][1];
      p.bgr[2] = rgb[i][0];
      p.ground = std::abs(p.h) <= b ? 1 : 0;
    }
  }
  // Which layer each point reached: a point near a band edge is visited by two bands (two
  // threads), each of which may mark it.
  std::unique_ptr<std::atomic<uint8_t>[]> used(new std::atomic<uint8_t>[pts.size()]);
  for (size_t k = 0; k < pts.size(); ++k) used[k].store(0, std::memory_order_relaxed);

  cv::Mat comp(H, W, CV_32FC3), valid(H, W, CV_8U);
  if (keep_layers) {
    out.roof.create(H, W, CV_32FC3);
    out.roof_alpha.create(H, W, CV_32F);
    out.ground.create(H, W, CV_32FC3);
    out.ground_weight.create(H, W, CV_32F);
  }
  const cv::Mat square = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * ri + 1, 2 * ri + 1));

  // One band of rows [y_lo, y_hi): the local top height, the splats, the composite. Each band
  // writes only its own rows and reads the points in row order, so every pixel sums the same
  // points in the same order whatever the thread count.
  auto run_band = [&](int y_lo, int y_hi, BandScratch& s) {
    // Per pixel maximum height of the elevated points, over the band and ri rows either side,
    // then its local maximum over the splat radius.
    const int a = std::max(0, y_lo - ri), z_hi = std::min(H, y_hi + ri);
    s.zmax.create(z_hi - a, W, CV_32F);
    s.zmax.setTo(cv::Scalar(-1e30f));
    for (size_t k = start[static_cast<size_t>(a)]; k < start[static_cast<size_t>(z_hi)]; ++k) {
      const GridPoint& p = pts[k];
      if (p.h <= b) continue;
      const int x = static_cast<int>(std::floor(p.x)), y = static_cast<int>(std::floor(p.y));
      if (x < 0 || x >= W || y < a || y >= z_hi) continue;
      float& z = s.zmax.ptr<float>(y - a)[x];
      z = std::max(z, p.h);
    }
    cv::dilate(s.zmax, s.hmax, square);

    const size_t rows = static_cast<size_t>(y_hi - y_lo), w = static_cast<size_t>(W);
    s.roof.assign(3 * rows * w, 0.0f);
    s.ground.assign(3 * rows * w, 0.0f);
    s.roof_w.assign(rows * w, 0.0f);
    s.ground_w.assign(rows * w, 0.0f);
    s.hits.assign(rows * w, 0);
    const size_t first = start[static_cast<size_t>(std::max(0, y_lo - ri - 1))];
    const size_t last = start[static_cast<size_t>(std::min(H, y_hi + ri + 1))];
    for (size_t k = first; k < last; ++k) {
      const GridPoint& p = pts[k];
      const float h = p.h;
      const bool is_ground = p.ground != 0;
      const float c0 = p.bgr[0], c1 = p.bgr[1], c2 = p.bgr[2];
      const int x0 = std::max(0, static_cast<int>(std::floor(p.x - R))),
                x1 = std::min(W - 1, static_cast<int>(std::floor(p.x + R)));
      const int y0 = std::max(y_lo, static_cast<int>(std::floor(p.y - R))),
                y1 = std::min(y_hi - 1, static_cast<int>(std::floor(p.y + R)));
      bool any = false;
      for (int y = y0; y <= y1; ++y) {
        const float dy = y + 0.5f - p.y;
        const size_t r = static_cast<size_t>(y - y_lo) * w;
        float* acc = (is_ground ? s.ground.data() : s.roof.data()) + 3 * r;
        float* wsum = (is_ground ? s.ground_w.data() : s.roof_w.data()) + r;
        const float* top = s.hmax.ptr<float>(y - a);
        int* hit = s.hits.data() + r;
        for (int x = x0; x <= x1; ++x) {
          const float dx = x + 0.5f - p.x, d2 = dx * dx + dy * dy;
          if (d2 > R * R) continue;
          float wt = kernel(d2);
          if (!is_ground) {
            if (h < top[x] - band) continue;
            wt *= roof_weight(top[x] - h);
            hit[x] += 1;
          }
          acc[3 * x] += c0 * wt;
          acc[3 * x + 1] += c1 * wt;
          acc[3 * x + 2] += c2 * wt;
          wsum[x] += wt;
          any = true;
        }
      }
      if (any) used[k].store(is_ground ? 1 : 2, std::memory_order_relaxed);
    }

    // composite = alpha * roof + (1 - alpha) * ground.
    for (int y = y_lo; y < y_hi; ++y) {
      const size_t r = static_cast<size_t>(y - y_lo) * w;
      const auto* roof_acc = reinterpret_cast<const cv::Vec3f*>(s.roof.data() + 3 * r);
      const auto* ground_acc = reinterpret_cast<const cv::Vec3f*>(s.ground.data() + 3 * r);
      const float* rw = s.roof_w.data() + r;
      const float* gws = s.ground_w.data() + r;
      const int* hit = s.hits.data() + r;
      auto* c = comp.ptr<cv::Vec3f>(y);
      uint8_t* v = valid.ptr<uint8_t>(y);
      for (int x = 0; x < W; ++x) {
        float al = hit[x] >= o.min_hits ? std::min(1.0f, rw[x]) : 0.0f;
        const float gw = gws[x];
        const cv::Vec3f cr = rw[x] > 0 ? roof_acc[x] / rw[x] : cv::Vec3f();
        const cv::Vec3f cg = gw > 0 ? ground_acc[x] / gw : cv::Vec3f();
        if (al > 0 && gw <= 0) al = 1.0f;  // a roof pixel with nothing beneath it: the roof alone
        c[x] = cr * al + cg * (1 - al);
        v[x] = (al > 0 || gw > 0) ? 255 : 0;
        if (keep_layers) {
          out.roof.ptr<cv::Vec3f>(y)[x] = cr;
          out.roof_alpha.ptr<float>(y)[x] = al;
          out.ground.ptr<cv::Vec3f>(y)[x] = cg;
          out.ground_weight.ptr<float>(y)[x] = gw;
        }
      }
    }
  };
  const int bands = (H + kBandRows - 1) / kBandRows;
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    BandScratch scratch;
    for (int t = range.start; t < range.end; ++t) run_band(t * kBandRows, std::min(H, (t + 1) * kBandRows), scratch);
  });
  for (size_t k = 0; k < pts.size(); ++k) {
    const uint8_t u = used[k].load(std::memory_order_relaxed);
    if (u == 1) ++out.ground_points;
    if (u == 2) ++out.roof_points;
  }

  push_pull_fill(comp, valid);
  cv::Mat small, holes_f;
  if (grid.supersample > 1) {
    cv::resize(comp, small, cv::Size(grid.width, grid.height), 0, 0, cv::INTER_LANCZOS4);
    cv::Mat inv;
    cv::bitwise_not(valid, inv);
    cv::resize(inv, holes_f, cv::Size(grid.width, grid.height), 0, 0, cv::INTER_AREA);
  } else {
    small = comp;
    cv::bitwise_not(valid, holes_f);
  }
  small.convertTo(out.image, CV_8UC3);
  cv::threshold(holes_f, out.holes, 127, 255, cv::THRESH_BINARY);
  out.hole_fraction = static_cast<double>(cv::countNonZero(out.holes)) / (grid.width * grid.height);
  return out;
}

}  // namespace dul
