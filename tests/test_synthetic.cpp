// Tests of the synthetic scene renderer: ray-cast geometry against closed-form
// depths, the sensor model (noise, dropouts, determinism) and the named scenes'
// ground truth (parts inside the bin, resting on something, never intersecting).
#include <graspability/synthetic/synthetic.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

namespace gr = graspability;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d pixelRay(const gr::SyntheticCamera& cam, int col, int row) {
  return {(col - cam.cx) / cam.fx, (row - cam.cy) / cam.fy, 1.0};
}

Eigen::Vector3d toVec(const pcl::PointXYZ& p) { return {p.x, p.y, p.z}; }

bool isFinite(const pcl::PointXYZ& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

// Signed distance-like inside tests in the solid's own frame (independent of the renderer).
bool insideBox(const gr::SceneBox& b, const Eigen::Vector3d& p, double shrink) {
  const Eigen::Vector3d q = b.pose.inverse() * p;
  const Eigen::Vector3d half = 0.5 * b.size_m;
  return (q.array().abs() < (half.array() - shrink)).all();
}
bool insideCylinder(const gr::SceneCylinder& c, const Eigen::Vector3d& p, double shrink) {
  const Eigen::Vector3d q = c.pose.inverse() * p;
  return std::abs(q.z()) < 0.5 * c.length_m - shrink &&
         std::hypot(q.x(), q.y()) < c.radius_m - shrink;
}
// Distance from p to the surface of a box (0 on the surface), for points outside or on it.
double boxSurfaceDistance(const gr::SceneBox& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = (b.pose.inverse() * p).cwiseAbs() - 0.5 * b.size_m;
  const double outside = q.cwiseMax(0.0).norm();
  return outside > 0.0 ? outside : -q.maxCoeff();
}
double cylinderSurfaceDistance(const gr::SceneCylinder& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = c.pose.inverse() * p;
  const double dr = std::hypot(q.x(), q.y()) - c.radius_m;
  const double dz = std::abs(q.z()) - 0.5 * c.length_m;
  if (dr <= 0.0 && dz <= 0.0) return std::min(-dr, -dz);
  return std::hypot(std::max(dr, 0.0), std::max(dz, 0.0));
}

bool samePoints(const Cloud& a, const Cloud& b) {
  return a.size() == b.size() &&
         std::memcmp(a.points.data(), b.points.data(), a.size() * sizeof(pcl::PointXYZ)) == 0;
}

}  // namespace

TEST(RenderScene, OrganizedCloudWithTheCameraSize) {
  const auto scene = gr::makeNamedScene("box", 0);
  const auto cloud = gr::renderScene(scene, 0);
  EXPECT_EQ(cloud->width, static_cast<std::uint32_t>(scene.camera.width));
  EXPECT_EQ(cloud->height, static_cast<std::uint32_t>(scene.camera.height));
  EXPECT_TRUE(cloud->isOrganized());
  EXPECT_FALSE(cloud->is_dense);
}

TEST(RenderScene, FloorPixelsHaveTheFloorDepth) {
  const auto scene = gr::makeNamedScene("box", 0);
  const auto cloud = gr::renderScene(scene, 0);
  // Image corners see the floor at z = 0.8 m, on their pixel ray.
  for (const auto& [col, row] : {std::pair{0, 0}, {319, 0}, {0, 239}, {319, 239}}) {
    const auto& p = (*cloud)(col, row);
    ASSERT_TRUE(isFinite(p));
    const Eigen::Vector3d expected = pixelRay(scene.camera, col, row) * 0.8;
    EXPECT_NEAR(p.x, expected.x(), 1e-6);
    EXPECT_NEAR(p.y, expected.y(), 1e-6);
    EXPECT_NEAR(p.z, 0.8, 1e-6);
  }
}

TEST(RenderScene, TiltedFloorDepthMatchesPlaneIntersection) {
  gr::SyntheticScene scene;
  scene.floor_normal = Eigen::Vector3d(0.0, -0.3, -1.0).normalized();
  scene.floor_offset_m = -0.7;
  const auto cloud = gr::renderScene(scene, 3);
  for (int row = 0; row < scene.camera.height; row += 17) {
    for (int col = 0; col < scene.camera.width; col += 13) {
      const Eigen::Vector3d d = pixelRay(scene.camera, col, row);
      const double t = scene.floor_offset_m / scene.floor_normal.dot(d);
      const auto& p = (*cloud)(col, row);
      ASSERT_TRUE(isFinite(p));
      EXPECT_NEAR(p.z, t, 1e-6);
      EXPECT_NEAR(scene.floor_normal.dot(toVec(p)), scene.floor_offset_m, 1e-6);
    }
  }
}

TEST(RenderScene, RaysMissingEverythingAreNaN) {
  // A vertical "floor" y = 0.5 m (below in the image): rays going up (d.y <= 0) miss it.
  gr::SyntheticScene scene;
  scene.floor_normal = {0, -1, 0};
  scene.floor_offset_m = -0.5;
  const auto cloud = gr::renderScene(scene, 0);
  for (int row = 0; row < scene.camera.height; ++row) {
    const double dy = pixelRay(scene.camera, 0, row).y();
    for (int col = 0; col < scene.camera.width; col += 31) {
      const auto& p = (*cloud)(col, row);
      if (dy <= 0.0) {
        EXPECT_TRUE(std::isnan(p.z)) << "row " << row;
      } else {
        ASSERT_TRUE(isFinite(p)) << "row " << row;
        EXPECT_NEAR(p.y, 0.5, 1e-6);
      }
    }
  }
}

TEST(RenderScene, BoxTopPixelsAreAtTheBoxTopDepth) {
  const auto scene = gr::makeNamedScene("box", 0);
  ASSERT_EQ(scene.boxes.size(), 1u);
  const auto& box = scene.boxes[0];
  const double top_z = box.pose.translation().z() - 0.5 * box.size_m.z();
  EXPECT_NEAR(top_z, 0.75, 1e-12);
  const auto cloud = gr::renderScene(scene, 0);
  int top_pixels = 0;
  for (int row = 0; row < scene.camera.height; ++row) {
    for (int col = 0; col < scene.camera.width; ++col) {
      const Eigen::Vector3d hit = pixelRay(scene.camera, col, row) * top_z;  // ray ∩ top plane
      const Eigen::Vector3d local = box.pose.inverse() * hit;
      const bool on_top = std::abs(local.x()) < 0.5 * box.size_m.x() - 1e-4 &&
                          std::abs(local.y()) < 0.5 * box.size_m.y() - 1e-4;
      const auto& p = (*cloud)(col, row);
      ASSERT_TRUE(isFinite(p));
      if (on_top) {
        ++top_pixels;
        EXPECT_NEAR(p.z, top_z, 1e-6);
      } else {
        EXPECT_GT(p.z, top_z + 1e-4);  // floor (the box's sides face away from the camera)
      }
    }
  }
  // 0.12 × 0.04 m at 0.75 m and f = 600 px: 96 × 32 pixels.
  EXPECT_NEAR(top_pixels, 96 * 32, 2 * (96 + 32));
}

TEST(RenderScene, CylinderPointsLieOnItsSurface) {
  const auto scene = gr::makeNamedScene("cylinder", 0);
  ASSERT_EQ(scene.cylinders.size(), 1u);
  const auto& cyl = scene.cylinders[0];
  const auto cloud = gr::renderScene(scene, 0);
  // The centre pixel sees the top of the lying cylinder: z = 0.8 − 2r.
  const auto& centre = (*cloud)(scene.camera.width / 2, scene.camera.height / 2);
  const Eigen::Vector3d d = pixelRay(scene.camera, scene.camera.width / 2, scene.camera.height / 2);
  // Exact ray / circle intersection in the cross-section (axis along camera x).
  const double y0 = 0.0, z0 = 0.8 - cyl.radius_m;
  const double a = d.y() * d.y() + 1.0, b = -2.0 * (d.y() * y0 + z0),
               c = y0 * y0 + z0 * z0 - cyl.radius_m * cyl.radius_m;
  const double t = (-b - std::sqrt(b * b - 4 * a * c)) / (2 * a);
  EXPECT_NEAR(centre.z, t, 1e-6);
  EXPECT_NEAR(centre.z, 0.8 - 2 * cyl.radius_m, 2e-4);
  int on_cylinder = 0;
  for (const auto& p : cloud->points) {
    ASSERT_TRUE(isFinite(p));
    if (std::abs(p.z - 0.8f) < 1e-6) continue;  // floor
    ++on_cylinder;
    EXPECT_NEAR(cylinderSurfaceDistance(cyl, toVec(p)), 0.0, 1e-6);
  }
  EXPECT_GT(on_cylinder, 1000);
}

TEST(RenderScene, SameSeedSameCloudDifferentSeedDifferentNoise) {
  auto scene = gr::makeNamedScene("box", 0);
  scene.camera.noise_sigma_m = 0.001;
  scene.camera.dropout_fraction = 0.05;
  const auto a = gr::renderScene(scene, 42);
  const auto b = gr::renderScene(scene, 42);
  const auto c = gr::renderScene(scene, 43);
  EXPECT_TRUE(samePoints(*a, *b));
  EXPECT_FALSE(samePoints(*a, *c));
}

TEST(RenderScene, DropoutFractionIsAsAsked) {
  auto scene = gr::makeNamedScene("box", 0);  // every pixel hits the floor or the box
  const auto full = gr::renderScene(scene, 1);
  for (const auto& p : full->points) ASSERT_TRUE(isFinite(p));
  for (const double fraction : {0.0, 0.2, 0.5}) {
    scene.camera.dropout_fraction = fraction;
    const auto cloud = gr::renderScene(scene, 1);
    std::size_t nan = 0;
    for (std::size_t i = 0; i < cloud->size(); ++i) {
      if (!isFinite((*cloud)[i])) {
        ++nan;
      } else {
        EXPECT_EQ((*cloud)[i].z, (*full)[i].z);  // kept points are untouched
      }
    }
    // 76,800 pixels: the binomial standard deviation of the fraction is < 0.002.
    EXPECT_NEAR(static_cast<double>(nan) / cloud->size(), fraction, 0.01);
  }
}

TEST(RenderScene, DepthNoiseHasTheAskedSigmaAndStaysOnTheRay) {
  auto scene = gr::makeNamedScene("box", 0);
  const auto clean = gr::renderScene(scene, 5);
  scene.camera.noise_sigma_m = 0.002;
  const auto noisy = gr::renderScene(scene, 5);
  double sum = 0.0, sum2 = 0.0;
  for (std::size_t i = 0; i < clean->size(); ++i) {
    const Eigen::Vector3d p = toVec((*noisy)[i]), q = toVec((*clean)[i]);
    const double dz = p.z() - q.z();
    sum += dz;
    sum2 += dz * dz;
    EXPECT_LT((p / p.z() - q / q.z()).norm(), 1e-5);  // same pixel ray
  }
  const double n = static_cast<double>(clean->size());
  const double mean = sum / n, sigma = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 1e-4);
  EXPECT_NEAR(sigma, 0.002, 0.0001);
}

TEST(RenderScene, RaycastSceneAgreesWithTheRenderer) {
  const auto scene = gr::makeNamedScene("bin", 11);
  const auto cloud = gr::renderScene(scene, 0);
  for (int row = 0; row < scene.camera.height; row += 23) {
    for (int col = 0; col < scene.camera.width; col += 19) {
      double t = 0.0;
      const bool hit = gr::raycastScene(scene, pixelRay(scene.camera, col, row), &t);
      const auto& p = (*cloud)(col, row);
      ASSERT_EQ(hit, isFinite(p));
      if (hit) {
        EXPECT_NEAR(p.z, t, 1e-6);
      }
    }
  }
  double t = 0.0;
  EXPECT_FALSE(gr::raycastScene(scene, {0.0, 0.0, -1.0}, &t));  // looking backwards
}

TEST(RenderScene, InvalidCameraThrows) {
  const auto base = gr::makeNamedScene("box", 0);
  auto expectThrow = [&](auto mutate) {
    auto scene = base;
    mutate(scene.camera);
    EXPECT_THROW(gr::renderScene(scene, 0), std::invalid_argument);
  };
  expectThrow([](gr::SyntheticCamera& c) { c.width = 0; });
  expectThrow([](gr::SyntheticCamera& c) { c.height = -3; });
  expectThrow([](gr::SyntheticCamera& c) { c.width = 1 << 20, c.height = 1 << 20; });
  expectThrow([](gr::SyntheticCamera& c) { c.fx = -1.0; });
  expectThrow([](gr::SyntheticCamera& c) { c.fy = std::numeric_limits<double>::quiet_NaN(); });
  expectThrow([](gr::SyntheticCamera& c) { c.cx = std::numeric_limits<double>::infinity(); });
  expectThrow([](gr::SyntheticCamera& c) { c.noise_sigma_m = -0.001; });
  expectThrow([](gr::SyntheticCamera& c) { c.dropout_fraction = 1.5; });
  expectThrow([](gr::SyntheticCamera& c) {
    c.dropout_fraction = std::numeric_limits<double>::quiet_NaN();
  });
  auto scene = base;
  scene.floor_normal = Eigen::Vector3d::Zero();
  EXPECT_THROW(gr::renderScene(scene, 0), std::invalid_argument);
}

TEST(NamedScenes, UnknownNameThrowsAndListsTheNames) {
  try {
    gr::makeNamedScene("pile", 0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("pile"), std::string::npos);
    for (const auto& name : gr::namedSceneNames()) EXPECT_NE(msg.find(name), std::string::npos);
  }
  for (const auto& name : gr::namedSceneNames()) EXPECT_NO_THROW(gr::makeNamedScene(name, 0));
}

TEST(NamedScenes, BinPartsDifferBySeedAndTheEmptyBinHasNone) {
  const auto a = gr::makeNamedScene("bin", 1), b = gr::makeNamedScene("bin", 2);
  const auto a2 = gr::makeNamedScene("bin", 1);
  ASSERT_EQ(a.boxes.size() + a.cylinders.size(), 10u);
  ASSERT_EQ(b.boxes.size() + b.cylinders.size(), 10u);
  EXPECT_FALSE(a.boxes.empty());
  EXPECT_FALSE(a.cylinders.empty());
  EXPECT_TRUE(a.boxes[0].pose.matrix().isApprox(a2.boxes[0].pose.matrix(), 0.0));
  EXPECT_GT((a.boxes[0].pose.translation() - b.boxes[0].pose.translation()).norm(), 1e-6);
  EXPECT_FALSE(samePoints(*gr::renderScene(a, 0), *gr::renderScene(b, 0)));

  const auto empty = gr::makeNamedScene("bin-empty", 1);
  EXPECT_TRUE(empty.has_bin);
  EXPECT_TRUE(empty.boxes.empty());
  EXPECT_TRUE(empty.cylinders.empty());
  EXPECT_EQ(empty.bin_size_m, a.bin_size_m);
  EXPECT_EQ(empty.bin_centre_m, a.bin_centre_m);
  EXPECT_EQ(empty.camera.width, a.camera.width);
  EXPECT_EQ(gr::binWallBoxes(empty).size(), 4u);
}

TEST(NamedScenes, BinCameraGivesAboutOneToTwoMillimetresPerPixel) {
  const auto scene = gr::makeNamedScene("bin", 0);
  const double floor_depth = scene.bin_centre_m.z();
  const double footprint_m = floor_depth / scene.camera.fx;
  EXPECT_GE(footprint_m, 0.001);
  EXPECT_LE(footprint_m, 0.002);
  // The whole bin, walls included, is in view.
  for (const auto& wall : gr::binWallBoxes(scene)) {
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d local(((corner & 1) ? 0.5 : -0.5) * wall.size_m.x(),
                                  ((corner & 2) ? 0.5 : -0.5) * wall.size_m.y(),
                                  ((corner & 4) ? 0.5 : -0.5) * wall.size_m.z());
      const Eigen::Vector3d p = wall.pose * local;
      const double col = scene.camera.fx * p.x() / p.z() + scene.camera.cx;
      const double row = scene.camera.fy * p.y() / p.z() + scene.camera.cy;
      EXPECT_GT(col, 0.0);
      EXPECT_LT(col, scene.camera.width - 1.0);
      EXPECT_GT(row, 0.0);
      EXPECT_LT(row, scene.camera.height - 1.0);
    }
  }
}

// Corners of a part's bounding box (a cylinder's in its own frame).
std::vector<Eigen::Vector3d> partCorners(const Eigen::Isometry3d& pose,
                                         const Eigen::Vector3d& size) {
  std::vector<Eigen::Vector3d> out;
  for (int corner = 0; corner < 8; ++corner)
    out.push_back(pose * Eigen::Vector3d(((corner & 1) ? 0.5 : -0.5) * size.x(),
                                         ((corner & 2) ? 0.5 : -0.5) * size.y(),
                                         ((corner & 4) ? 0.5 : -0.5) * size.z()));
  return out;
}

TEST(NamedScenes, BinPartsStayInsideRestOnSomethingAndNeverIntersect) {
  for (const std::uint32_t seed : {0u, 1u, 7u, 123u}) {
    const auto scene = gr::makeNamedScene("bin", seed);
    struct Part {
      Eigen::Isometry3d pose;
      Eigen::Vector3d size;
      bool box;
      std::size_t index;
    };
    std::vector<Part> parts;
    for (std::size_t i = 0; i < scene.boxes.size(); ++i)
      parts.push_back({scene.boxes[i].pose, scene.boxes[i].size_m, true, i});
    for (std::size_t i = 0; i < scene.cylinders.size(); ++i) {
      const auto& c = scene.cylinders[i];
      parts.push_back({c.pose, {2 * c.radius_m, 2 * c.radius_m, c.length_m}, false, i});
    }
    const double floor_z = scene.bin_centre_m.z();
    std::vector<double> bottoms, tops;
    for (const auto& part : parts) {
      double bottom = -1e9, top = 1e9;  // z of the lowest / highest corner
      for (const auto& p : partCorners(part.pose, part.size)) {
        // ≥ 2 cm from the inner wall faces, below the floor never.
        EXPECT_LE(std::abs(p.x() - scene.bin_centre_m.x()),
                  0.5 * scene.bin_size_m.x() - 0.02 + 1e-9);
        EXPECT_LE(std::abs(p.y() - scene.bin_centre_m.y()),
                  0.5 * scene.bin_size_m.y() - 0.02 + 1e-9);
        EXPECT_LE(p.z(), floor_z + 1e-9);
        bottom = std::max(bottom, p.z());
        top = std::min(top, p.z());
      }
      EXPECT_GE(top, floor_z - scene.bin_size_m.z());  // the pile stays below the wall top
      bottoms.push_back(bottom);
      tops.push_back(top);
      // Lying flat: the local axis with the vertical extent is the camera z.
      EXPECT_NEAR(bottom - top, part.box ? part.size.z() : part.size.x(), 1e-9);
    }
    // Each part rests on the floor or exactly on the top of another part.
    for (std::size_t i = 0; i < parts.size(); ++i) {
      bool supported = std::abs(bottoms[i] - floor_z) < 1e-9;
      for (std::size_t j = 0; j < parts.size() && !supported; ++j)
        supported = j != i && std::abs(bottoms[i] - tops[j]) < 1e-9;
      EXPECT_TRUE(supported) << "seed " << seed << " part " << i;
    }
    // No interpenetration: sample each part's interior and test against all others.
    for (std::size_t i = 0; i < parts.size(); ++i) {
      for (int s = 0; s < 7 * 7 * 7; ++s) {
        const Eigen::Vector3d f((s % 7) / 6.0 - 0.5, ((s / 7) % 7) / 6.0 - 0.5,
                                (s / 49) / 6.0 - 0.5);
        Eigen::Vector3d local = f.cwiseProduct(parts[i].size) * 0.98;
        if (!parts[i].box && std::hypot(local.x(), local.y()) > 0.49 * parts[i].size.x()) continue;
        const Eigen::Vector3d p = parts[i].pose * local;
        for (const auto& b : scene.boxes) {
          if (parts[i].box && &b == &scene.boxes[parts[i].index]) continue;
          EXPECT_FALSE(insideBox(b, p, 1e-6)) << "seed " << seed;
        }
        for (const auto& c : scene.cylinders) {
          if (!parts[i].box && &c == &scene.cylinders[parts[i].index]) continue;
          EXPECT_FALSE(insideCylinder(c, p, 1e-6)) << "seed " << seed;
        }
      }
    }
  }
}

TEST(NamedScenes, BinPointsAreOnASurfaceAndNeverInsideASolid) {
  const auto scene = gr::makeNamedScene("bin", 5);
  const auto walls = gr::binWallBoxes(scene);
  const auto cloud = gr::renderScene(scene, 0);
  std::size_t finite = 0;
  for (const auto& pt : cloud->points) {
    if (!isFinite(pt)) continue;
    ++finite;
    const Eigen::Vector3d p = toVec(pt);
    double nearest = std::abs(scene.floor_normal.dot(p) - scene.floor_offset_m);
    EXPECT_LE(scene.floor_offset_m - scene.floor_normal.dot(p), 1e-6);  // not below the floor
    for (const auto& w : walls) {
      ASSERT_FALSE(insideBox(w, p, 1e-5));
      nearest = std::min(nearest, std::abs(boxSurfaceDistance(w, p)));
    }
    for (const auto& b : scene.boxes) {
      ASSERT_FALSE(insideBox(b, p, 1e-5));
      nearest = std::min(nearest, std::abs(boxSurfaceDistance(b, p)));
    }
    for (const auto& c : scene.cylinders) {
      ASSERT_FALSE(insideCylinder(c, p, 1e-5));
      nearest = std::min(nearest, std::abs(cylinderSurfaceDistance(c, p)));
    }
    ASSERT_LT(nearest, 1e-5);
  }
  EXPECT_GT(finite, cloud->size() * 9 / 10);
}

TEST(NamedScenes, ObliqueBoxIsInViewOnATiltedFloor) {
  const auto scene = gr::makeNamedScene("oblique-box", 0);
  const Eigen::Vector3d n = scene.floor_normal.normalized();
  EXPECT_NEAR(std::acos(-n.z()) * 180.0 / kPi, 30.0,
              1e-9);  // floor normal 30° off the optical axis
  ASSERT_EQ(scene.boxes.size(), 1u);
  const auto& box = scene.boxes[0];
  // Standing on the floor: its bottom face is on the plane, its z axis along the normal.
  const Eigen::Vector3d bottom_centre = box.pose * Eigen::Vector3d(0, 0, 0.5 * box.size_m.z());
  EXPECT_NEAR(n.dot(bottom_centre), scene.floor_offset_m / scene.floor_normal.norm(), 1e-12);
  EXPECT_NEAR(std::abs(box.pose.linear().col(2).dot(n)), 1.0, 1e-12);
  const auto cloud = gr::renderScene(scene, 0);
  // Every box corner projects inside the image, and box-top points are rendered.
  for (const auto& p : partCorners(box.pose, box.size_m)) {
    const double col = scene.camera.fx * p.x() / p.z() + scene.camera.cx;
    const double row = scene.camera.fy * p.y() / p.z() + scene.camera.cy;
    EXPECT_GT(col, 0.0);
    EXPECT_LT(col, scene.camera.width - 1.0);
    EXPECT_GT(row, 0.0);
    EXPECT_LT(row, scene.camera.height - 1.0);
  }
  const double top_offset = scene.floor_offset_m / scene.floor_normal.norm() + box.size_m.z();
  int top_points = 0;
  for (const auto& pt : cloud->points)
    if (isFinite(pt) && std::abs(n.dot(toVec(pt)) - top_offset) < 1e-6) ++top_points;
  EXPECT_GT(top_points, 1000);
  // The foot of the perpendicular from the camera lies on the floor along the normal.
  const Eigen::Vector3d foot = gr::floorPointUnderCamera(scene);
  EXPECT_NEAR(scene.floor_normal.dot(foot), scene.floor_offset_m, 1e-12);
  EXPECT_NEAR(foot.normalized().cross(n).norm(), 0.0, 1e-12);
}
