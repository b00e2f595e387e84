// See raster_reference_fixture.h: kept unchanged so that the banded rasteriser is checked
// against what it replaced.
#include "tests/geometry/raster_reference_fixture.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace dul::test {
namespace {

void reference_push_pull_fill(cv::Mat& img, const cv::Mat& valid) {
  if (cv::countNonZero(valid) == valid.rows * valid.cols) return;
  if (cv::countNonZero(valid) == 0) return;
  // Weighted 2x2 downsampling until the level has no hole, then fill upwards.
  cv::Mat w;
  valid.convertTo(w, CV_32F, 1.0 / 255.0);
  std::vector<cv::Mat> cols{img.clone()}, weights{w};
  for (int level = 0; level < 16; ++level) {
    const cv::Mat& c = cols.back();
    const cv::Mat& ww = weights.back();
    if (c.rows <= 1 && c.cols <= 1) break;
    if (cv::countNonZero(ww) == ww.rows * ww.cols) break;
    const int h = (c.rows + 1) / 2, wd = (c.cols + 1) / 2;
    cv::Mat nc(h, wd, CV_32FC3, cv::Scalar::all(0)), nw(h, wd, CV_32F, cv::Scalar(0));
    for (int r = 0; r < c.rows; ++r)
      for (int q = 0; q < c.cols; ++q) {
        const float a = ww.at<float>(r, q);
        if (a <= 0) continue;
        nc.at<cv::Vec3f>(r / 2, q / 2) += c.at<cv::Vec3f>(r, q) * a;
        nw.at<float>(r / 2, q / 2) += a;
      }
    for (int r = 0; r < h; ++r)
      for (int q = 0; q < wd; ++q) {
        float& a = nw.at<float>(r, q);
        if (a > 0) {
          nc.at<cv::Vec3f>(r, q) /= a;
          a = 1;
        }
      }
    cols.push_back(nc);
    weights.push_back(nw);
  }
  for (size_t l = cols.size() - 1; l > 0; --l) {
    cv::Mat& fine = cols[l - 1];
    cv::Mat& fw = weights[l - 1];
    const cv::Mat& coarse = cols[l];
    for (int r = 0; r < fine.rows; ++r)
      for (int q = 0; q < fine.cols; ++q)
        if (fw.at<float>(r, q) <= 0) {
          fine.at<cv::Vec3f>(r, q) = coarse.at<cv::Vec3f>(r / 2, q / 2);
          fw.at<float>(r, q) = 1;
        }
  }
  img = cols[0];
}

}  // namespace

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

}  // namespace

LayerImages reference_rasterize_layers(const std::vector<Eigen::Vector3f>& uvh,
                                       const std::vector<std::array<uint8_t, 3>>& rgb, const OrthoGrid& grid,
                                       const RasterOptions& o) {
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

  // Fine-grid positions, and the points bucketed by row (counting sort): rows are then visited in
  // order, which keeps the accumulators in cache and lets threads own bands of rows.
  const size_t n = uvh.size();
  std::vector<float> px(n), py(n);
  std::vector<int> row(n);
  std::vector<size_t> start(static_cast<size_t>(H) + 2, 0);
  for (size_t i = 0; i < n; ++i) {
    px[i] = static_cast<float>((uvh[i][0] - u0) / fr);
    py[i] = static_cast<float>((v1 - uvh[i][1]) / fr);
    const bool in = px[i] >= -R && py[i] >= -R && px[i] < W + R && py[i] < H + R;
    const bool kind = std::abs(uvh[i][2]) <= b || uvh[i][2] > b;
    row[i] = in && kind ? std::clamp(static_cast<int>(std::floor(py[i])), 0, H - 1) : -1;
    if (row[i] >= 0)
      ++start[static_cast<size_t>(row[i]) + 1];
    else
      ++out.dropped_points;
  }
  for (int y = 0; y < H; ++y) start[static_cast<size_t>(y) + 1] += start[static_cast<size_t>(y)];
  std::vector<size_t> order(start[static_cast<size_t>(H)]);
  {
    std::vector<size_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < n; ++i)
      if (row[i] >= 0) order[fill[static_cast<size_t>(row[i])]++] = i;
  }

  cv::Mat zmax(H, W, CV_32F, cv::Scalar(-1e30f));
  cv::Mat roof(H, W, CV_32FC3, cv::Scalar::all(0)), roof_w(H, W, CV_32F, cv::Scalar(0)),
      hits(H, W, CV_32S, cv::Scalar(0));
  cv::Mat ground(H, W, CV_32FC3, cv::Scalar::all(0)), ground_w(H, W, CV_32F, cv::Scalar(0));
  std::vector<uint8_t> used(n, 0);

  // Threads own disjoint bands of rows; a point near a band edge is visited by both bands, each
  // writing only its own rows, so the result does not depend on the thread count.
  const int threads = std::max(1, std::min(cv::getNumThreads(), H / std::max(1, 4 * ri + 1)));
  auto bands = [&](auto&& body) {
    cv::parallel_for_(cv::Range(0, threads), [&](const cv::Range& r) {
      for (int t = r.start; t < r.end; ++t) {
        const int y_lo = H * t / threads, y_hi = H * (t + 1) / threads;
        const size_t first = start[static_cast<size_t>(std::max(0, y_lo - ri - 1))];
        const size_t last = start[static_cast<size_t>(std::min(H, y_hi + ri + 1))];
        body(y_lo, y_hi, first, last);
      }
    });
  };

  // Per pixel maximum height of the elevated points.
  bands([&](int y_lo, int y_hi, size_t first, size_t last) {
    for (size_t k = first; k < last; ++k) {
      const size_t i = order[k];
      if (uvh[i][2] <= b) continue;
      const int x = static_cast<int>(std::floor(px[i])), y = static_cast<int>(std::floor(py[i]));
      if (x < 0 || x >= W || y < y_lo || y >= y_hi) continue;
      float& z = zmax.ptr<float>(y)[x];
      z = std::max(z, uvh[i][2]);
    }
  });
  // Its local maximum over the splat radius.
  cv::Mat hmax;
  cv::dilate(zmax, hmax, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * ri + 1, 2 * ri + 1)));

  bands([&](int y_lo, int y_hi, size_t first, size_t last) {
    for (size_t k = first; k < last; ++k) {
      const size_t i = order[k];
      const float h = uvh[i][2];
      const bool is_ground = std::abs(h) <= b;
      const float c0 = rgb[i][2], c1 = rgb[i][1], c2 = rgb[i][0];  // BGR
      const int x0 = std::max(0, static_cast<int>(std::floor(px[i] - R))),
                x1 = std::min(W - 1, static_cast<int>(std::floor(px[i] + R)));
      const int y0 = std::max(y_lo, static_cast<int>(std::floor(py[i] - R))),
                y1 = std::min(y_hi - 1, static_cast<int>(std::floor(py[i] + R)));
      bool any = false;
      for (int y = y0; y <= y1; ++y) {
        const float dy = y + 0.5f - py[i];
        float* acc = is_ground ? ground.ptr<float>(y) : roof.ptr<float>(y);
        float* wsum = is_ground ? ground_w.ptr<float>(y) : roof_w.ptr<float>(y);
        const float* top = hmax.ptr<float>(y);
        int* hit = hits.ptr<int>(y);
        for (int x = x0; x <= x1; ++x) {
          const float dx = x + 0.5f - px[i], d2 = dx * dx + dy * dy;
          if (d2 > R * R) continue;
          float w = kernel(d2);
          if (!is_ground) {
            if (h < top[x] - band) continue;
            w *= roof_weight(top[x] - h);
            hit[x] += 1;
          }
          acc[3 * x] += c0 * w;
          acc[3 * x + 1] += c1 * w;
          acc[3 * x + 2] += c2 * w;
          wsum[x] += w;
          any = true;
        }
      }
      if (any) used[i] = is_ground ? 1 : 2;
    }
  });
  for (size_t i = 0; i < n; ++i) {
    if (used[i] == 1) ++out.ground_points;
    if (used[i] == 2) ++out.roof_points;
  }

  cv::Mat alpha(H, W, CV_32F), comp(H, W, CV_32FC3), valid(H, W, CV_8U);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      float a = hits.at<int>(y, x) >= o.min_hits ? std::min(1.0f, roof_w.at<float>(y, x)) : 0.0f;
      const float gw = ground_w.at<float>(y, x);
      const cv::Vec3f cr = roof_w.at<float>(y, x) > 0 ? roof.at<cv::Vec3f>(y, x) / roof_w.at<float>(y, x) : cv::Vec3f();
      const cv::Vec3f cg = gw > 0 ? ground.at<cv::Vec3f>(y, x) / gw : cv::Vec3f();
      if (a > 0 && gw <= 0) a = 1.0f;  // a roof pixel with nothing beneath it: the roof alone
      alpha.at<float>(y, x) = a;
      comp.at<cv::Vec3f>(y, x) = cr * a + cg * (1 - a);
      valid.at<uint8_t>(y, x) = (a > 0 || gw > 0) ? 255 : 0;
      roof.at<cv::Vec3f>(y, x) = cr;
      ground.at<cv::Vec3f>(y, x) = cg;
    }
  out.roof = roof;
  out.roof_alpha = alpha;
  out.ground = ground;
  out.ground_weight = ground_w;

  reference_push_pull_fill(comp, valid);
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

}  // namespace dul::test
