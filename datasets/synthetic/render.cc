#include "datasets/synthetic/render.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/runtime/rng.h"

namespace dul::synth {
namespace {

constexpr double kDeg = M_PI / 180.0;

cv::Vec3d cross(const cv::Vec3d& a, const cv::Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

cv::Vec3f sky(double dz) {
  const float t = static_cast<float>(std::clamp(dz, 0.0, 1.0));
  return cv::Vec3f(0.62f, 0.72f, 0.86f) * (1 - t) + cv::Vec3f(0.35f, 0.50f, 0.80f) * t;
}

struct Hit {
  bool sky = true;
  cv::Vec3f color;
  double depth = 0;
  uint8_t label = kVoid;
};

// Marches one ray through the height field with a 2D DDA over the cells.
Hit cast(const Scene& sc, const std::vector<uint8_t>& lit, const Light& light, const cv::Vec3d& o, const cv::Vec3d& d,
         const cv::Vec3d& forward) {
  Hit hit;
  const double E = sc.extent, top = sc.max_height + 0.05;
  auto finish = [&](const cv::Vec3d& p, const cv::Vec3f& col, uint8_t lab) {
    hit.sky = false;
    hit.color = col;
    hit.label = lab;
    hit.depth = (p - o).dot(forward);
    return hit;
  };
  auto far_ground = [&]() {
    if (d[2] >= -1e-9) {
      hit.color = sky(d[2]);
      return hit;
    }
    const double t = -o[2] / d[2];
    const cv::Vec3d p = o + t * d;
    uint8_t lab = kGround;
    const cv::Vec3f a = sc.far_albedo(p[0], p[1], &lab);
    return finish(p, shade(a, cv::Vec3f(0, 0, 1), true, light), lab);
  };

  // Enter the slab z <= top and the grid's xy box.
  double t0 = 0, t1 = 1e9;
  if (o[2] > top) {
    if (d[2] >= 0) return far_ground();
    t0 = (o[2] - top) / -d[2];
  }
  for (int a = 0; a < 2; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < 0 || o[a] > E) return far_ground();
      continue;
    }
    double ta = (0 - o[a]) / d[a], tb = (E - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 >= t1) return far_ground();

  const cv::Vec3d p0 = o + (t0 + 1e-9) * d;
  int i = std::clamp(static_cast<int>(p0[0] / sc.cell), 0, sc.n - 1);
  int j = std::clamp(static_cast<int>(p0[1] / sc.cell), 0, sc.n - 1);
  const int si = d[0] > 0 ? 1 : -1, sj = d[1] > 0 ? 1 : -1;
  const double inv_x = std::abs(d[0]) > 1e-12 ? 1.0 / std::abs(d[0]) : 1e30;
  const double inv_y = std::abs(d[1]) > 1e-12 ? 1.0 / std::abs(d[1]) : 1e30;
  const double dtx = sc.cell * inv_x, dty = sc.cell * inv_y;
  double tmx = d[0] > 0 ? ((i + 1) * sc.cell - o[0]) * inv_x : (o[0] - i * sc.cell) * inv_x;
  double tmy = d[1] > 0 ? ((j + 1) * sc.cell - o[1]) * inv_y : (o[1] - j * sc.cell) * inv_y;
  if (std::abs(d[0]) <= 1e-12) tmx = 1e30;
  if (std::abs(d[1]) <= 1e-12) tmy = 1e30;
  double t = t0;
  int axis = -1;  // axis crossed to enter the current cell; -1: entered from above
  int prev_i = i, prev_j = j;
  while (true) {
    const size_t k = sc.idx(i, j);
    const double h = sc.height[k];
    const double z_in = o[2] + t * d[2];
    const double t_out = std::min(tmx, tmy);
    if (z_in <= h && axis >= 0) {
      // Entered through a vertical face: a wall (or the side of a tree).
      const cv::Vec3d p = o + t * d;
      const int b = sc.owner[k];
      cv::Vec3f n = axis == 0 ? cv::Vec3f(static_cast<float>(-si), 0, 0) : cv::Vec3f(0, static_cast<float>(-sj), 0);
      const bool front_lit = lit[sc.idx(prev_i, prev_j)] != 0;
      if (b >= 0) {
        const double s = axis == 0 ? p[1] : p[0];
        return finish(p, shade(sc.facade(b, s, p[2]), n, front_lit, light), kWall);
      }
      return finish(p, shade(sc.albedo[k] * 0.8f, n, front_lit, light), sc.label[k] == kTree ? kTree : sc.label[k]);
    }
    const double z_out = o[2] + t_out * d[2];
    if (z_out <= h || z_in <= h) {
      // Crosses the cell's top surface inside the cell.
      const double th = d[2] < 0 ? std::max(t, (o[2] - h) / -d[2]) : t;
      const cv::Vec3d p = o + th * d;
      return finish(p, shade(sc.albedo[k], sc.normal[k], lit[k] != 0, light), sc.label[k]);
    }
    prev_i = i;
    prev_j = j;
    if (tmx < tmy) {
      i += si;
      t = tmx;
      tmx += dtx;
      axis = 0;
    } else {
      j += sj;
      t = tmy;
      tmy += dty;
      axis = 1;
    }
    if (!sc.inside(i, j)) return far_ground();
    if (t > t1 + sc.cell * 2) return far_ground();
  }
}

}  // namespace

cv::Vec3f Light::direction() const {
  const double az = azimuth_deg * kDeg, el = elevation_deg * kDeg;
  return cv::Vec3f(static_cast<float>(std::cos(el) * std::cos(az)), static_cast<float>(std::cos(el) * std::sin(az)),
                   static_cast<float>(std::sin(el)));
}

cv::Vec3f shade(const cv::Vec3f& albedo, const cv::Vec3f& normal, bool lit, const Light& light) {
  const float ndl = std::max(0.0f, normal.dot(light.direction()));
  const float f = static_cast<float>(light.ambient + (lit ? light.intensity * ndl : 0.0));
  return albedo * f;
}

cv::Vec3b encode(const cv::Vec3f& c) {
  cv::Vec3b out;
  for (int k = 0; k < 3; ++k)
    out[k] = static_cast<uint8_t>(std::lround(255.0 * std::pow(std::clamp(c[k], 0.0f, 1.0f), 1.0 / 2.2)));
  return out;
}

std::vector<uint8_t> compute_shadows(const Scene& sc, const Light& light) {
  std::vector<uint8_t> lit(sc.height.size(), 1);
  const cv::Vec3f s = light.direction();
  const double horiz = std::hypot(s[0], s[1]);
  if (horiz < 1e-6) return lit;
  const double ux = s[0] / horiz, uy = s[1] / horiz, rise = s[2] / horiz;  // height gained per metre
  const double step = sc.cell;
  for (int j = 0; j < sc.n; ++j)
    for (int i = 0; i < sc.n; ++i) {
      const size_t k = sc.idx(i, j);
      double x = (i + 0.5) * sc.cell, y = (j + 0.5) * sc.cell, z = sc.height[k] + 0.05;
      while (z < sc.max_height) {
        x += ux * step;
        y += uy * step;
        z += rise * step;
        const int ii = static_cast<int>(std::floor(x / sc.cell)), jj = static_cast<int>(std::floor(y / sc.cell));
        if (!sc.inside(ii, jj)) break;
        if (sc.height[sc.idx(ii, jj)] > z) {
          lit[k] = 0;
          break;
        }
      }
    }
  return lit;
}

PinholeCamera PinholeCamera::look_at(const cv::Vec3d& eye, const cv::Vec3d& target, double fov_deg, int w, int h) {
  PinholeCamera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = 0.5 * w / std::tan(0.5 * fov_deg * kDeg);
  c.cx = 0.5 * w;
  c.cy = 0.5 * h;
  const cv::Vec3d f = cv::normalize(target - eye);
  cv::Vec3d right = cross(f, cv::Vec3d(0, 0, 1));
  right = cv::norm(right) < 1e-9 ? cv::Vec3d(1, 0, 0) : cv::normalize(right);
  const cv::Vec3d down = cross(f, right);
  c.R = {right[0], right[1], right[2], down[0], down[1], down[2], f[0], f[1], f[2]};
  c.C = {eye[0], eye[1], eye[2]};
  return c;
}

colmap::Camera PinholeCamera::colmap_camera(uint32_t id) const {
  colmap::Camera cam;
  cam.id = id;
  cam.model = "PINHOLE";
  cam.width = static_cast<uint64_t>(width);
  cam.height = static_cast<uint64_t>(height);
  cam.params = {fx, fy, cx, cy};
  return cam;
}

colmap::Image PinholeCamera::colmap_image(uint32_t id, uint32_t camera_id, const std::string& name) const {
  colmap::Image im;
  im.id = id;
  im.camera_id = camera_id;
  im.name = name;
  im.q = colmap::quaternion_from_rotation(R);
  for (int r = 0; r < 3; ++r) im.t[r] = -(R[3 * r] * C[0] + R[3 * r + 1] * C[1] + R[3 * r + 2] * C[2]);
  return im;
}

ViewRender render_view(const Scene& sc, const std::vector<uint8_t>& lit, const Light& light, const PinholeCamera& cam,
                       int supersample) {
  ViewRender out;
  out.color = cv::Mat(cam.height, cam.width, CV_8UC3);
  out.depth = cv::Mat(cam.height, cam.width, CV_32F);
  out.label = cv::Mat(cam.height, cam.width, CV_8U);
  const cv::Vec3d o(cam.C[0], cam.C[1], cam.C[2]);
  const cv::Vec3d right(cam.R[0], cam.R[1], cam.R[2]), down(cam.R[3], cam.R[4], cam.R[5]),
      fwd(cam.R[6], cam.R[7], cam.R[8]);
  const int ss = std::max(1, supersample);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      auto ray = [&](double pu, double pv) {
        const double x = (pu - cam.cx) / cam.fx, y = (pv - cam.cy) / cam.fy;
        return cv::normalize(right * x + down * y + fwd);
      };
      const Hit centre = cast(sc, lit, light, o, ray(u + 0.5, v + 0.5), fwd);
      cv::Vec3f acc(0, 0, 0);
      if (ss == 1) {
        acc = centre.color;
      } else {
        for (int a = 0; a < ss; ++a)
          for (int b = 0; b < ss; ++b)
            acc += cast(sc, lit, light, o, ray(u + (a + 0.5) / ss, v + (b + 0.5) / ss), fwd).color;
        acc *= 1.0f / (ss * ss);
      }
      const cv::Vec3b rgb = encode(acc);
      out.color.at<cv::Vec3b>(v, u) = cv::Vec3b(rgb[2], rgb[1], rgb[0]);
      out.depth.at<float>(v, u) = centre.sky ? 0.0f : static_cast<float>(centre.depth);
      out.label.at<uint8_t>(v, u) = centre.label;
    }
  return out;
}

cv::Mat render_satellite(const Scene& sc, const std::vector<uint8_t>& lit, const Light& light, const Appearance& look,
                         double extent_m, int size, int supersample, uint64_t seed) {
  cv::Mat img(size, size, CV_32FC3);
  const double g = extent_m / size, x0 = sc.extent / 2 - extent_m / 2, y1 = sc.extent / 2 + extent_m / 2;
  const int ss = std::max(1, supersample);
  const cv::Vec3f autumn(0.46f, 0.36f, 0.14f);
  for (int r = 0; r < size; ++r)
    for (int c = 0; c < size; ++c) {
      cv::Vec3f acc(0, 0, 0);
      for (int a = 0; a < ss; ++a)
        for (int b = 0; b < ss; ++b) {
          const double x = x0 + (c + (a + 0.5) / ss) * g, y = y1 - (r + (b + 0.5) / ss) * g;
          const int i = static_cast<int>(std::floor(x / sc.cell)), j = static_cast<int>(std::floor(y / sc.cell));
          cv::Vec3f albedo, n(0, 0, 1);
          bool is_lit = true;
          uint8_t lab = kGround;
          if (sc.inside(i, j)) {
            const size_t k = sc.idx(i, j);
            albedo = sc.albedo[k];
            n = sc.normal[k];
            is_lit = lit[k] != 0;
            lab = sc.label[k];
          } else {
            albedo = sc.far_albedo(x, y, &lab);
          }
          // Season: vegetation (trees, and green ground) drifts towards autumn colours.
          if (look.season > 0 && (lab == kTree || (lab == kGround && albedo[1] > albedo[0] * 1.2f)))
            albedo = albedo * (1.0f - static_cast<float>(look.season)) +
                     autumn * static_cast<float>(look.season) * (albedo[1] / 0.35f);
          acc += shade(albedo, n, is_lit, light);
        }
      acc *= 1.0f / (ss * ss);
      const cv::Vec3b rgb = encode(acc);
      img.at<cv::Vec3f>(r, c) = cv::Vec3f(rgb[2], rgb[1], rgb[0]);  // BGR, 0..255
    }
  if (look.saturation != 1.0 || look.brightness != 1.0) {
    for (int r = 0; r < size; ++r)
      for (int c = 0; c < size; ++c) {
        cv::Vec3f& p = img.at<cv::Vec3f>(r, c);
        const float grey = (p[0] + p[1] + p[2]) / 3.0f;
        p = (cv::Vec3f(grey, grey, grey) + (p - cv::Vec3f(grey, grey, grey)) * static_cast<float>(look.saturation)) *
            static_cast<float>(look.brightness);
      }
  }
  if (look.blur_px > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), look.blur_px);
  if (look.noise > 0) {
    Rng rng(mix_seed(seed, 0x5a7e11));
    for (int r = 0; r < size; ++r)
      for (int c = 0; c < size; ++c) {
        cv::Vec3f& p = img.at<cv::Vec3f>(r, c);
        for (int k = 0; k < 3; ++k) {
          // Box-Muller from the portable generator.
          const double u1 = std::max(1e-12, rng.uniform(0, 1)), u2 = rng.uniform(0, 1);
          p[k] += static_cast<float>(look.noise * std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2));
        }
      }
  }
  cv::Mat out;
  img.convertTo(out, CV_8UC3);  // saturating, rounding
  return out;
}

PointCloud scene_cloud(const Scene& sc, const std::vector<uint8_t>& lit, const Light& light, double spacing) {
  PointCloud cloud;
  const int stride = std::max(1, static_cast<int>(std::lround(spacing / sc.cell)));
  auto add = [&](double x, double y, double z, const cv::Vec3f& linear) {
    const cv::Vec3b c = encode(linear);
    cloud.add(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z), c[0], c[1], c[2]);
  };
  for (int j = 0; j < sc.n; j += stride)
    for (int i = 0; i < sc.n; i += stride) {
      const size_t k = sc.idx(i, j);
      add((i + 0.5) * sc.cell, (j + 0.5) * sc.cell, sc.height[k],
          shade(sc.albedo[k], sc.normal[k], lit[k] != 0, light));
    }
  // Walls: vertical faces between a cell and its +x / +y neighbour.
  const double dz = sc.cell * stride;
  for (int j = 0; j < sc.n; j += stride)
    for (int i = 0; i < sc.n; i += stride) {
      for (int axis = 0; axis < 2; ++axis) {
        const int ni = i + (axis == 0 ? 1 : 0), nj = j + (axis == 1 ? 1 : 0);
        if (!sc.inside(ni, nj)) continue;
        const size_t a = sc.idx(i, j), b = sc.idx(ni, nj);
        const double ha = sc.height[a], hb = sc.height[b];
        if (std::abs(ha - hb) < 2 * dz) continue;
        const size_t hi = ha > hb ? a : b, lo = ha > hb ? b : a;
        const double x = axis == 0 ? (i + 1) * sc.cell : (i + 0.5) * sc.cell;
        const double y = axis == 1 ? (j + 1) * sc.cell : (j + 0.5) * sc.cell;
        const float sign = ha > hb ? 1.0f : -1.0f;  // the wall faces the lower side
        const cv::Vec3f n = axis == 0 ? cv::Vec3f(sign, 0, 0) : cv::Vec3f(0, sign, 0);
        const int b_owner = sc.owner[hi];
        for (double z = std::min(ha, hb) + dz / 2; z < std::max(ha, hb); z += dz) {
          const cv::Vec3f albedo = b_owner >= 0 ? sc.facade(b_owner, axis == 0 ? y : x, z) : sc.albedo[hi] * 0.8f;
          add(x, y, z, shade(albedo, n, lit[lo] != 0, light));
        }
      }
    }
  return cloud;
}

}  // namespace dul::synth
