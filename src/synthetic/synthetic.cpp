/// @file synthetic/synthetic.cpp
/// @brief Ray-cast synthetic organized clouds with known ground truth.

#include <graspability/synthetic/synthetic.h>

#include "detail/angles.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

namespace graspability {
namespace {

using detail::kPi;
constexpr double kEps = 1e-12;

/// Ray / plane {n·p = c}, ray from the origin.
bool hitPlane(const Eigen::Vector3d& n, double c, const Eigen::Vector3d& d, double& t) {
  const double nd = n.dot(d);
  if (std::abs(nd) < kEps) return false;
  t = c / nd;
  return t > kEps;
}

/// Ray / box (slab method in the box frame), ray from the camera origin.
bool hitBox(const SceneBox& box, const Eigen::Vector3d& d, double& t) {
  const Eigen::Matrix3d rt = box.pose.linear().transpose();
  const Eigen::Vector3d o = rt * (-box.pose.translation());
  const Eigen::Vector3d dl = rt * d;
  const Eigen::Vector3d half = 0.5 * box.size_m;
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (std::abs(dl[k]) < kEps) {
      if (o[k] < -half[k] || o[k] > half[k]) return false;
      continue;
    }
    double t0 = (-half[k] - o[k]) / dl[k];
    double t1 = (half[k] - o[k]) / dl[k];
    if (t0 > t1) std::swap(t0, t1);
    t_near = std::max(t_near, t0);
    t_far = std::min(t_far, t1);
    if (t_near > t_far) return false;
  }
  if (t_near > kEps) {
    t = t_near;
    return true;
  }
  return false;  // camera inside or box behind the camera
}

/// Ray / finite cylinder with caps, local axis z, ray from the camera origin.
bool hitCylinder(const SceneCylinder& cyl, const Eigen::Vector3d& d, double& t) {
  const Eigen::Matrix3d rt = cyl.pose.linear().transpose();
  const Eigen::Vector3d o = rt * (-cyl.pose.translation());
  const Eigen::Vector3d dl = rt * d;
  const double r2 = cyl.radius_m * cyl.radius_m, half = 0.5 * cyl.length_m;
  double best = std::numeric_limits<double>::infinity();
  // Side: (ox + t dx)² + (oy + t dy)² = r².
  const double a = dl.x() * dl.x() + dl.y() * dl.y();
  if (a > kEps) {
    const double b = 2.0 * (o.x() * dl.x() + o.y() * dl.y());
    const double c = o.x() * o.x() + o.y() * o.y() - r2;
    const double disc = b * b - 4.0 * a * c;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      for (const double ts : {(-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)}) {
        if (ts > kEps && std::abs(o.z() + ts * dl.z()) <= half) {
          best = std::min(best, ts);
          break;  // the smaller root first
        }
      }
    }
  }
  // Caps: z = ±half, x² + y² ≤ r².
  if (std::abs(dl.z()) > kEps) {
    for (const double zc : {-half, half}) {
      const double tc = (zc - o.z()) / dl.z();
      if (tc <= kEps) continue;
      const double x = o.x() + tc * dl.x(), y = o.y() + tc * dl.y();
      if (x * x + y * y <= r2) best = std::min(best, tc);
    }
  }
  if (best < std::numeric_limits<double>::infinity()) {
    t = best;
    return true;
  }
  return false;
}

void checkCamera(const SyntheticCamera& cam) {
  std::ostringstream msg;
  msg << "graspability::renderScene: ";
  if (cam.width <= 0 || cam.height <= 0 ||
      static_cast<long long>(cam.width) * cam.height > 100'000'000LL) {
    msg << "image size " << cam.width << " x " << cam.height
        << " must be positive and at most 1e8 pixels";
    throw std::invalid_argument(msg.str());
  }
  if (!(cam.fx > 0.0) || !(cam.fy > 0.0) || !std::isfinite(cam.fx) || !std::isfinite(cam.fy) ||
      !std::isfinite(cam.cx) || !std::isfinite(cam.cy)) {
    msg << "focal lengths fx = " << cam.fx << ", fy = " << cam.fy
        << " must be finite and > 0 (pixels) and cx = " << cam.cx << ", cy = " << cam.cy
        << " finite";
    throw std::invalid_argument(msg.str());
  }
  if (!(cam.noise_sigma_m >= 0.0) || !std::isfinite(cam.noise_sigma_m)) {
    msg << "noise_sigma_m = " << cam.noise_sigma_m << " must be finite and >= 0";
    throw std::invalid_argument(msg.str());
  }
  if (!(cam.dropout_fraction >= 0.0 && cam.dropout_fraction <= 1.0)) {
    msg << "dropout_fraction = " << cam.dropout_fraction << " must be in [0, 1]";
    throw std::invalid_argument(msg.str());
  }
}

/// Bin frame: columns x (camera x projected onto the floor), y, z (down, into the floor).
Eigen::Matrix3d binAxes(const SyntheticScene& scene) {
  const Eigen::Vector3d z = -scene.floor_normal.normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z.x() * z;
  if (x.norm() < 0.1) x = Eigen::Vector3d::UnitY() - z.y() * z;
  x.normalize();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return r;
}

/// Axis-aligned-in-bin footprint of a part: centre (x, y), half extents along
/// its own axes and its yaw; used for the stacking test (separating axes).
struct Footprint {
  double x, y, half_l, half_w, yaw, top;
};

bool footprintsOverlap(const Footprint& a, const Footprint& b) {
  const Eigen::Vector2d ca(a.x, a.y), cb(b.x, b.y);
  const Eigen::Vector2d axes[4] = {{std::cos(a.yaw), std::sin(a.yaw)},
                                   {-std::sin(a.yaw), std::cos(a.yaw)},
                                   {std::cos(b.yaw), std::sin(b.yaw)},
                                   {-std::sin(b.yaw), std::cos(b.yaw)}};
  auto radius = [](const Footprint& f, const Eigen::Vector2d& axis) {
    const Eigen::Vector2d ex(std::cos(f.yaw), std::sin(f.yaw)),
        ey(-std::sin(f.yaw), std::cos(f.yaw));
    return f.half_l * std::abs(ex.dot(axis)) + f.half_w * std::abs(ey.dot(axis));
  };
  for (const auto& axis : axes) {
    if (std::abs((cb - ca).dot(axis)) > radius(a, axis) + radius(b, axis)) return false;
  }
  return true;
}

SyntheticScene makeBinScene(std::uint32_t seed, bool with_parts) {
  SyntheticScene s;
  s.camera.width = 640;
  s.camera.height = 480;
  s.camera.fx = s.camera.fy = 600.0;  // 0.8 m / 600 px ≈ 1.3 mm per pixel on the bin floor
  s.camera.cx = 319.5;
  s.camera.cy = 239.5;
  s.floor_normal = {0, 0, -1};
  s.floor_offset_m = -0.8;
  s.has_bin = true;
  s.bin_centre_m = {0, 0, 0.8};
  s.bin_size_m = {0.36, 0.28, 0.12};
  s.bin_wall_thickness_m = 0.01;
  if (!with_parts) return s;

  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };
  const Eigen::Matrix3d bin = binAxes(s);
  const double wall_clearance_m = 0.02;
  std::vector<Footprint> placed;
  for (int i = 0; i < 10; ++i) {
    const bool is_box = (i % 2 == 0);
    double length, width, height, radius = 0.0;
    if (is_box) {
      length = uniform(0.08, 0.12);
      width = uniform(0.03, 0.04);
      height = uniform(0.02, 0.03);
    } else {
      radius = uniform(0.012, 0.02);
      length = uniform(0.08, 0.12);
      width = height = 2.0 * radius;
    }
    const double yaw = uniform(-kPi, kPi);
    // Axis-aligned half extents of the rotated footprint keep it off the walls.
    const double ex = 0.5 * (std::abs(std::cos(yaw)) * length + std::abs(std::sin(yaw)) * width);
    const double ey = 0.5 * (std::abs(std::sin(yaw)) * length + std::abs(std::cos(yaw)) * width);
    const double rx = std::max(0.0, 0.5 * s.bin_size_m.x() - wall_clearance_m - ex);
    const double ry = std::max(0.0, 0.5 * s.bin_size_m.y() - wall_clearance_m - ey);
    // It rests on the highest earlier part its footprint overlaps (or the floor).
    // A position that would pile it above 2 cm below the wall top is redrawn
    // (up to 20 times; the lowest draw is kept) so the pile stays in the bin.
    Footprint fp{0.0, 0.0, 0.5 * length, 0.5 * width, yaw, 0.0};
    double base = std::numeric_limits<double>::infinity();
    for (int attempt = 0; attempt < 20; ++attempt) {
      Footprint candidate{uniform(-rx, rx), uniform(-ry, ry), 0.5 * length, 0.5 * width, yaw, 0.0};
      double candidate_base = 0.0;  // height above the bin floor it rests on
      for (const auto& other : placed)
        if (footprintsOverlap(candidate, other))
          candidate_base = std::max(candidate_base, other.top);
      if (candidate_base < base) {
        base = candidate_base;
        fp = candidate;
      }
      if (base + height <= s.bin_size_m.z() - 0.02) break;
    }
    fp.top = base + height;
    placed.push_back(fp);

    const double centre_up = base + 0.5 * height;
    const Eigen::Vector3d centre = s.bin_centre_m + bin * Eigen::Vector3d(fp.x, fp.y, -centre_up);
    const Eigen::Matrix3d yaw_rot =
        bin * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    if (is_box) {
      SceneBox b;
      b.pose.linear() = yaw_rot;
      b.pose.translation() = centre;
      b.size_m = {length, width, height};
      s.boxes.push_back(b);
    } else {
      // Lying cylinder: its axis (local z) along the yaw direction in the floor plane.
      SceneCylinder c;
      Eigen::Matrix3d r;
      r.col(2) = yaw_rot.col(0);  // axis
      r.col(0) = yaw_rot.col(2);  // down
      r.col(1) = r.col(2).cross(r.col(0));
      c.pose.linear() = r;
      c.pose.translation() = centre;
      c.radius_m = radius;
      c.length_m = length;
      s.cylinders.push_back(c);
    }
  }
  return s;
}

/// Narrow-field camera (1.3 mm per pixel at 0.8 m) for the single-object scenes.
SyntheticCamera singleObjectCamera() {
  SyntheticCamera cam;
  cam.width = 320;
  cam.height = 240;
  cam.fx = cam.fy = 600.0;
  cam.cx = 159.5;
  cam.cy = 119.5;
  return cam;
}

SyntheticScene makeBoxScene() {
  SyntheticScene s;
  s.camera = singleObjectCamera();
  SceneBox b;
  b.size_m = {0.12, 0.04, 0.05};
  b.pose.translation() = Eigen::Vector3d(0.0, 0.0, 0.8 - 0.5 * b.size_m.z());
  s.boxes.push_back(b);
  return s;
}

}  // namespace

std::vector<SceneBox> binWallBoxes(const SyntheticScene& scene) {
  std::vector<SceneBox> walls;
  if (!scene.has_bin) return walls;
  const Eigen::Matrix3d bin = binAxes(scene);
  const double lx = scene.bin_size_m.x(), ly = scene.bin_size_m.y(), h = scene.bin_size_m.z();
  const double t = scene.bin_wall_thickness_m;
  auto add = [&](const Eigen::Vector3d& centre_bin, const Eigen::Vector3d& size) {
    SceneBox b;
    b.pose.linear() = bin;
    b.pose.translation() = scene.bin_centre_m + bin * centre_bin;
    b.size_m = size;
    walls.push_back(b);
  };
  // Long walls (±y) span the corners; short walls (±x) fit between them.
  add({0.0, -(0.5 * ly + 0.5 * t), -0.5 * h}, {lx + 2.0 * t, t, h});
  add({0.0, +(0.5 * ly + 0.5 * t), -0.5 * h}, {lx + 2.0 * t, t, h});
  add({-(0.5 * lx + 0.5 * t), 0.0, -0.5 * h}, {t, ly, h});
  add({+(0.5 * lx + 0.5 * t), 0.0, -0.5 * h}, {t, ly, h});
  return walls;
}

namespace {
/// Nearest hit along `direction` of the floor (unit normal n, offset c), the
/// bin walls and the scene's objects; infinity if none.
double nearestHit(const SyntheticScene& scene, const std::vector<SceneBox>& walls,
                  const Eigen::Vector3d& n, double c, const Eigen::Vector3d& direction) {
  double best = std::numeric_limits<double>::infinity(), t = 0.0;
  if (hitPlane(n, c, direction, t)) best = std::min(best, t);
  for (const auto& w : walls)
    if (hitBox(w, direction, t)) best = std::min(best, t);
  for (const auto& b : scene.boxes)
    if (hitBox(b, direction, t)) best = std::min(best, t);
  for (const auto& cyl : scene.cylinders)
    if (hitCylinder(cyl, direction, t)) best = std::min(best, t);
  return best;
}
}  // namespace

bool raycastScene(const SyntheticScene& scene, const Eigen::Vector3d& direction, double* t_hit) {
  const std::vector<SceneBox> walls = binWallBoxes(scene);
  const Eigen::Vector3d n = scene.floor_normal.normalized();
  const double c = scene.floor_offset_m / scene.floor_normal.norm();
  const double best = nearestHit(scene, walls, n, c, direction);
  if (!(best < std::numeric_limits<double>::infinity())) return false;
  if (t_hit) *t_hit = best;
  return true;
}

Eigen::Vector3d floorPointUnderCamera(const SyntheticScene& scene) {
  const double norm = scene.floor_normal.norm();
  return scene.floor_normal * (scene.floor_offset_m / (norm * norm));
}

pcl::PointCloud<pcl::PointXYZ>::Ptr renderScene(const SyntheticScene& scene, std::uint32_t seed) {
  const SyntheticCamera& cam = scene.camera;
  checkCamera(cam);
  if (!scene.floor_normal.allFinite() || scene.floor_normal.norm() < kEps ||
      !std::isfinite(scene.floor_offset_m)) {
    throw std::invalid_argument(
        "graspability::renderScene: floor_normal must be a finite non-zero vector and "
        "floor_offset_m finite");
  }
  const std::vector<SceneBox> walls = binWallBoxes(scene);
  const Eigen::Vector3d n = scene.floor_normal.normalized();
  const double c = scene.floor_offset_m / scene.floor_normal.norm();

  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->width = static_cast<std::uint32_t>(cam.width);
  cloud->height = static_cast<std::uint32_t>(cam.height);
  cloud->is_dense = false;
  cloud->points.resize(static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height));

  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int row = 0; row < cam.height; ++row) {
    for (int col = 0; col < cam.width; ++col) {
      // Both draws happen for every pixel, so the stream does not depend on the geometry.
      const double depth_noise = cam.noise_sigma_m * noise(rng);
      const bool dropped = unit(rng) < cam.dropout_fraction;
      pcl::PointXYZ& p = (*cloud)(static_cast<std::size_t>(col), static_cast<std::size_t>(row));
      const Eigen::Vector3d d((col - cam.cx) / cam.fx, (row - cam.cy) / cam.fy, 1.0);
      const double best = nearestHit(scene, walls, n, c, d);
      if (dropped || !(best < std::numeric_limits<double>::infinity())) {
        p.x = p.y = p.z = nan;
        continue;
      }
      // d.z = 1, so t is the depth: the noise moves the point along its ray.
      const Eigen::Vector3d q = d * (best + depth_noise);
      p.x = static_cast<float>(q.x());
      p.y = static_cast<float>(q.y());
      p.z = static_cast<float>(q.z());
    }
  }
  return cloud;
}

std::vector<std::string> namedSceneNames() {
  return {"box", "cylinder", "bin", "bin-empty", "oblique-box"};
}

SyntheticScene makeNamedScene(const std::string& name, std::uint32_t seed) {
  if (name == "box") return makeBoxScene();
  if (name == "cylinder") {
    SyntheticScene s;
    s.camera = singleObjectCamera();
    SceneCylinder cyl;
    cyl.radius_m = 0.02;
    cyl.length_m = 0.15;
    // Lying along camera x: local z (axis) = camera x.
    Eigen::Matrix3d r;
    r.col(0) = Eigen::Vector3d::UnitZ();
    r.col(1) = Eigen::Vector3d::UnitX().cross(Eigen::Vector3d::UnitZ());  // −y
    r.col(2) = Eigen::Vector3d::UnitX();
    cyl.pose.linear() = r;
    cyl.pose.translation() = Eigen::Vector3d(0.0, 0.0, 0.8 - cyl.radius_m);
    s.cylinders.push_back(cyl);
    return s;
  }
  if (name == "bin") return makeBinScene(seed, true);
  if (name == "bin-empty") return makeBinScene(seed, false);
  if (name == "oblique-box") {
    // The box scene seen by a camera tilted 30° about its y axis, still looking
    // at the box: rotate the world about the floor point F on the optical axis,
    // p_cam = R (p_world − F) + F. Tilting about y puts the box's sensor shadow
    // beyond one of its ends (along its long axis), not beside its long sides
    // where the fingers of a grasp across the short side go.
    SyntheticScene s = makeBoxScene();
    const Eigen::Vector3d f(0.0, 0.0, 0.8);
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(30.0 * kPi / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Isometry3d world_to_cam =
        Eigen::Translation3d(f) * Eigen::Isometry3d(r) * Eigen::Translation3d(-f);
    s.floor_normal = r * s.floor_normal;
    s.floor_offset_m = s.floor_normal.dot(f);  // F lies on the floor
    for (auto& b : s.boxes) b.pose = world_to_cam * b.pose;
    return s;
  }
  std::ostringstream msg;
  msg << "graspability::makeNamedScene: unknown scene '" << name << "' (known:";
  for (const auto& n : namedSceneNames()) msg << ' ' << n;
  msg << ')';
  throw std::invalid_argument(msg.str());
}

}  // namespace graspability
