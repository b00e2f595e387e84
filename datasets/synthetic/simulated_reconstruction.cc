#include "datasets/synthetic/simulated_reconstruction.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "core/runtime/rng.h"
#include "datasets/synthetic/scene.h"

namespace dul::synth {
namespace {

Eigen::Matrix3d row_major(const std::array<double, 9>& r) {
  Eigen::Matrix3d m;
  m << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  return m;
}

std::array<double, 9> to_array(const Eigen::Matrix3d& m) {
  return {m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2)};
}

// Least-squares meeting point of the optical axes: what the cameras look at.
Eigen::Vector3d look_at(const colmap::Model& m) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& [id, im] : m.images) {
    const auto R = im.rotation();
    const auto c = im.center();
    const Eigen::Vector3d d = Eigen::Vector3d(R[6], R[7], R[8]).normalized();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * Eigen::Vector3d(c[0], c[1], c[2]);
  }
  return A.colPivHouseholderQr().solve(b);
}

}  // namespace

SimulatedReconstruction simulate_reconstruction(const colmap::Model& truth, const ReconstructionSimOptions& o,
                                                uint64_t seed) {
  o.validate();
  Rng rng(mix_seed(seed, 0x5f3d));
  SimulatedReconstruction sim;
  // The frame: a uniform rotation (a normalised 4-D normal draw), a log-uniform scale, an offset.
  // Draws one by one: the order of a call's arguments is the compiler's.
  auto draw3 = [&rng] {
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v[k] = rng.normal();
    return v;
  };
  const double qw = rng.normal();
  const Eigen::Vector3d qv = draw3();
  Eigen::Quaterniond q(qw, qv[0], qv[1], qv[2]);
  q.normalize();
  const Eigen::Matrix3d Q = q.toRotationMatrix();
  sim.scale = std::exp(rng.uniform(-std::log(o.max_scale), std::log(o.max_scale)));
  const Eigen::Vector3d T = 10 * draw3();
  sim.rotation = to_array(Q);
  sim.translation = {T[0], T[1], T[2]};

  std::vector<double> dist;
  const Eigen::Vector3d target = look_at(truth);
  for (const auto& [id, im] : truth.images) {
    const auto c = im.center();
    dist.push_back((Eigen::Vector3d(c[0], c[1], c[2]) - target).norm());
  }
  std::nth_element(dist.begin(), dist.begin() + static_cast<long>(dist.size() / 2), dist.end());
  const double spread = dist.empty() ? 1.0 : dist[dist.size() / 2];

  sim.model.cameras = truth.cameras;
  const double severity = std::exp(o.severity_sigma * rng.normal());
  const double rot_sigma = severity * o.rotation_sigma_deg * M_PI / 180, center_sigma = severity * o.center_sigma;
  for (const auto& [id, im] : truth.images) {
    const auto c = im.center();
    // x_cam = R X + t with X = Q^T (X' - T) / s: the camera's rotation becomes R Q^T.
    const Eigen::Vector3d axis = draw3() * rot_sigma;  // drawn either way: the stream stays the same
    const Eigen::Matrix3d dR = axis.norm() > 0 ? Eigen::AngleAxisd(axis.norm(), axis.normalized()).toRotationMatrix()
                                               : Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d R = dR * row_major(im.rotation()) * Q.transpose();
    Eigen::Vector3d C = sim.scale * (Q * Eigen::Vector3d(c[0], c[1], c[2])) + T;
    for (int k = 0; k < 3; ++k) C[k] += sim.scale * center_sigma * spread * rng.normal();
    const Eigen::Vector3d t = -R * C;
    colmap::Image out = im;
    out.q = colmap::quaternion_from_rotation(to_array(R));
    out.t = {t[0], t[1], t[2]};
    out.points2d.clear();
    sim.model.images[id] = out;
  }
  return sim;
}

}  // namespace dul::synth
