// Tests of template_bank.h: exact area-coverage rasterisation against closed
// forms and supersampling, template conventions (centre, axes), symmetry,
// continuity in (d, θ), and error paths.

#include <graspability/hand/hand_model.h>
#include <graspability/templates/template_bank.h>

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using graspability::HandModel;
using graspability::HandState;
using graspability::Polygon2d;
using graspability::TemplateBank;
using graspability::TemplatePair;

constexpr double kPi = 3.14159265358979323846;
const std::string kHandsDir = std::string(GRASPABILITY_SOURCE_DIR) + "/hands/";

std::vector<HandModel> allHands() {
  return {HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03),
          HandModel::threeFinger(0.01, 0.015, 0.02, 0.06, 0.03),
          HandModel::fromFile(kHandsDir + "polygon_example.yaml")};
}

double sum(const cv::Mat& m) { return cv::sum(m)[0]; }

double l1(const cv::Mat& a, const cv::Mat& b) { return cv::norm(a, b, cv::NORM_L1); }

// Overlap of [lo, hi] with [c − 0.5, c + 0.5].
double overlap1d(double lo, double hi, int c) {
  return std::max(0.0, std::min(hi, c + 0.5) - std::max(lo, c - 0.5));
}

// Point-in-polygon (even–odd), for the supersampling reference.
bool inside(const Polygon2d& poly, double x, double y) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& a = poly[i];
    const auto& b = poly[j];
    if ((a.y() > y) != (b.y() > y) && x < (b.x() - a.x()) * (y - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

// ---------------------------------------------------------------------------
// rasterizePolygon

TEST(RasterizePolygon, AxisAlignedRectangleIsExact) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(1.0, 18.0);
  for (int trial = 0; trial < 20; ++trial) {
    double x0 = u(rng), x1 = u(rng), y0 = u(rng), y1 = u(rng);
    if (x0 > x1) std::swap(x0, x1);
    if (y0 > y1) std::swap(y0, y1);
    cv::Mat img = cv::Mat::zeros(20, 20, CV_32F);
    graspability::rasterizePolygon({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, img);
    for (int r = 0; r < img.rows; ++r) {
      for (int c = 0; c < img.cols; ++c) {
        EXPECT_NEAR(img.at<float>(r, c), overlap1d(x0, x1, c) * overlap1d(y0, y1, r), 1e-6)
            << r << "," << c;
      }
    }
  }
}

TEST(RasterizePolygon, NonConvexPolygonMatchesSupersampling) {
  // A star (non-convex, simple), both orientations.
  Polygon2d star;
  for (int k = 0; k < 10; ++k) {
    const double rad = (k % 2 == 0) ? 9.0 : 3.5;
    const double a = k * kPi / 5 + 0.1;
    star.emplace_back(12.3 + rad * std::cos(a), 11.7 + rad * std::sin(a));
  }
  const Polygon2d reversed(star.rbegin(), star.rend());
  cv::Mat img = cv::Mat::zeros(24, 25, CV_32F), img_rev = cv::Mat::zeros(24, 25, CV_32F);
  graspability::rasterizePolygon(star, img);
  graspability::rasterizePolygon(reversed, img_rev);
  EXPECT_LT(l1(img, img_rev), 1e-4);
  EXPECT_NEAR(sum(img), std::abs(graspability::polygonArea(star)), 1e-4);
  const int n = 48;  // samples per pixel side
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      int hits = 0;
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j)
          hits += inside(star, c - 0.5 + (j + 0.5) / n, r - 0.5 + (i + 0.5) / n);
      }
      EXPECT_NEAR(img.at<float>(r, c), static_cast<double>(hits) / (n * n), 0.03) << r << "," << c;
      EXPECT_GE(img.at<float>(r, c), 0.0f);
      EXPECT_LE(img.at<float>(r, c), 1.0f);
    }
  }
}

// Rotated rectangles (convex: the cells inside both of a row's edge
// crossings are set to 1 without clipping) at many angles: the sum is the
// area, every cell agrees with supersampling, and a cell whose corners all
// lie inside is exactly 1, one whose corners all lie outside (and that no
// edge crosses) exactly 0.
TEST(RasterizePolygon, RotatedRectanglesMatchSupersampling) {
  const int n = 24;  // samples per pixel side
  for (int deg = 0; deg < 180; deg += 13) {
    SCOPED_TRACE("angle " + std::to_string(deg) + " deg");
    const double a = deg * kPi / 180.0, ca = std::cos(a), sa = std::sin(a);
    Polygon2d rect;
    for (const auto& [u, v] : {std::pair{-7.3, -3.1}, {7.3, -3.1}, {7.3, 3.1}, {-7.3, 3.1}})
      rect.emplace_back(12.2 + ca * u - sa * v, 11.9 + sa * u + ca * v);
    cv::Mat img = cv::Mat::zeros(24, 25, CV_32F);
    graspability::rasterizePolygon(rect, img);
    EXPECT_NEAR(sum(img), std::abs(graspability::polygonArea(rect)), 1e-4);
    for (int r = 0; r < img.rows; ++r) {
      for (int c = 0; c < img.cols; ++c) {
        int hits = 0, corners = 0;
        for (int i = 0; i < n; ++i) {
          for (int j = 0; j < n; ++j)
            hits += inside(rect, c - 0.5 + (j + 0.5) / n, r - 0.5 + (i + 0.5) / n);
        }
        for (int k = 0; k < 4; ++k) corners += inside(rect, c - 0.5 + (k & 1), r - 0.5 + (k >> 1));
        const float v = img.at<float>(r, c);
        EXPECT_NEAR(v, static_cast<double>(hits) / (n * n), 0.05) << r << "," << c;
        if (corners == 4) {
          EXPECT_EQ(v, 1.0f) << r << "," << c;
        }
        if (corners == 0 && hits == 0) {
          EXPECT_EQ(v, 0.0f) << r << "," << c;
        }
      }
    }
  }
}

// Polygons that turn one way at every vertex yet are not convex must not
// take the convex whole-cell shortcut: a notched square whose reflex vertex
// is given twice (both turns there are 0) or that repeats its first vertex
// at the end, and a pentagram (it turns the same way at each tip, twice
// around). Both orientations. Against supersampling (the notched square is
// simple); for the pentagram, the cells no sample of which the star covers
// must stay (about) 0 and those it covers at every sample (about) 1.
TEST(RasterizePolygon, RepeatedVerticesAndStarsAreNotTakenForConvex) {
  const int n = 24;
  const Polygon2d notched = {{2.2, 2.3}, {16.7, 2.3}, {16.7, 16.4},
                             {9.4, 9.1}, {9.4, 9.1},  {2.2, 16.4}};
  Polygon2d closed = {{2.2, 2.3}, {16.7, 2.3}, {16.7, 16.4}, {9.4, 9.1}, {2.2, 16.4}};
  closed.push_back(closed.front());
  for (const Polygon2d& base : {notched, closed}) {
    for (int flip = 0; flip < 2; ++flip) {
      const Polygon2d poly = flip ? Polygon2d(base.rbegin(), base.rend()) : base;
      cv::Mat img = cv::Mat::zeros(20, 20, CV_32F);
      graspability::rasterizePolygon(poly, img);
      EXPECT_NEAR(sum(img), std::abs(graspability::polygonArea(poly)), 1e-4);
      for (int r = 0; r < img.rows; ++r) {
        for (int c = 0; c < img.cols; ++c) {
          int hits = 0;
          for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j)
              hits += inside(poly, c - 0.5 + (j + 0.5) / n, r - 0.5 + (i + 0.5) / n);
          EXPECT_NEAR(img.at<float>(r, c), static_cast<double>(hits) / (n * n), 0.05)
              << r << "," << c;
        }
      }
    }
  }
  // Nonzero winding of the star at (x, y).
  auto winding = [](const Polygon2d& p, double x, double y) {
    int w = 0;
    for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
      const auto& a = p[j];
      const auto& b = p[i];
      const double side = (b.x() - a.x()) * (y - a.y()) - (x - a.x()) * (b.y() - a.y());
      if (a.y() <= y && b.y() > y && side > 0) ++w;
      if (b.y() <= y && a.y() > y && side < 0) --w;
    }
    return w;
  };
  Polygon2d star;
  for (int k = 0; k < 5; ++k) {
    const double a = (2 * k) * 2 * kPi / 5 + 0.3;  // every second point of a pentagon
    star.emplace_back(12.1 + 10.0 * std::cos(a), 11.8 + 10.0 * std::sin(a));
  }
  for (int flip = 0; flip < 2; ++flip) {
    const Polygon2d poly = flip ? Polygon2d(star.rbegin(), star.rend()) : star;
    cv::Mat img = cv::Mat::zeros(24, 25, CV_32F);
    graspability::rasterizePolygon(poly, img);
    int empty = 0, full = 0;
    for (int r = 0; r < img.rows; ++r) {
      for (int c = 0; c < img.cols; ++c) {
        int covered = 0;
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j)
            covered += winding(poly, c - 0.5 + (j + 0.5) / n, r - 0.5 + (i + 0.5) / n) != 0;
        // (up to the slivers the samples miss)
        if (covered == 0) {
          ++empty;
          EXPECT_NEAR(img.at<float>(r, c), 0.0f, 0.01) << r << "," << c;
        }
        if (covered == n * n) {
          ++full;
          EXPECT_NEAR(img.at<float>(r, c), 1.0f, 0.01) << r << "," << c;
        }
      }
    }
    EXPECT_GT(empty, 100);
    EXPECT_GT(full, 20);
  }
}

TEST(RasterizePolygon, AddsAndClampsToOne) {
  cv::Mat img = cv::Mat::zeros(10, 10, CV_32F);
  const Polygon2d a = {{1.5, 1.5}, {6.5, 1.5}, {6.5, 6.5}, {1.5, 6.5}};  // pixels 2..6
  const Polygon2d b = {{4.5, 4.5}, {8.5, 4.5}, {8.5, 8.5}, {4.5, 8.5}};  // pixels 5..8
  graspability::rasterizePolygon(a, img);
  graspability::rasterizePolygon(b, img);
  EXPECT_FLOAT_EQ(img.at<float>(5, 5), 1.0f);  // covered twice, clamped
  EXPECT_FLOAT_EQ(img.at<float>(3, 3), 1.0f);
  EXPECT_FLOAT_EQ(img.at<float>(8, 8), 1.0f);
  EXPECT_FLOAT_EQ(img.at<float>(0, 0), 0.0f);
  EXPECT_NEAR(sum(img), 25 + 16 - 4, 1e-5);  // union area
  // A half-covered pixel plus the same half again reaches exactly 1.
  cv::Mat half = cv::Mat::zeros(3, 3, CV_32F);
  graspability::rasterizePolygon({{0.5, 0.5}, {1.5, 0.5}, {1.5, 1.0}, {0.5, 1.0}}, half);
  EXPECT_NEAR(half.at<float>(1, 1), 0.5, 1e-6);
  graspability::rasterizePolygon({{0.5, 0.5}, {1.5, 0.5}, {1.5, 1.0}, {0.5, 1.0}}, half);
  EXPECT_NEAR(half.at<float>(1, 1), 1.0, 1e-6);
}

TEST(RasterizePolygon, ClipsToTheImage) {
  cv::Mat img = cv::Mat::zeros(10, 10, CV_32F);
  // Square of side 6 centred on pixel (0, 0): only the quarter [−0.5, 3] × [−0.5, 3] is inside.
  graspability::rasterizePolygon({{-3, -3}, {3, -3}, {3, 3}, {-3, 3}}, img);
  EXPECT_NEAR(sum(img), 3.5 * 3.5, 1e-5);
  cv::Mat empty = cv::Mat::zeros(10, 10, CV_32F);
  graspability::rasterizePolygon({{20, 20}, {30, 20}, {30, 30}}, empty);
  graspability::rasterizePolygon({{-30, -30}, {-20, -30}, {-20, -20}}, empty);
  EXPECT_EQ(cv::countNonZero(empty), 0);
}

TEST(RasterizePolygon, DegenerateInputAddsNothing) {
  cv::Mat img = cv::Mat::zeros(5, 5, CV_32F);
  graspability::rasterizePolygon({}, img);
  graspability::rasterizePolygon({{1, 1}, {3, 3}}, img);
  graspability::rasterizePolygon({{1, 1}, {2, 2}, {3, 3}}, img);  // collinear
  EXPECT_EQ(cv::countNonZero(img), 0);
}

TEST(RasterizePolygon, RejectsBadInput) {
  cv::Mat wrong = cv::Mat::zeros(5, 5, CV_64F);
  EXPECT_THROW(graspability::rasterizePolygon({{1, 1}, {3, 1}, {3, 3}}, wrong),
               std::invalid_argument);
  cv::Mat img = cv::Mat::zeros(5, 5, CV_32F);
  EXPECT_THROW(graspability::rasterizePolygon({{1, 1}, {std::nan(""), 1}, {3, 3}}, img),
               std::invalid_argument);
  EXPECT_THROW(graspability::rasterizePolygon({{1, 1}, {INFINITY, 1}, {3, 3}}, img),
               std::invalid_argument);
  EXPECT_EQ(cv::countNonZero(img), 0);
}

// ---------------------------------------------------------------------------
// TemplateBank

TEST(TemplateBank, SizeCoversTheHand) {
  for (const auto& hand : allHands()) {
    for (double res : {0.001, 0.002, 0.0007}) {
      const TemplateBank bank(hand, res);
      EXPECT_EQ(bank.radius_px(), static_cast<int>(std::ceil(hand.maxRadius_m() / res)) + 1);
      EXPECT_EQ(bank.size_px(), 2 * bank.radius_px() + 1);
      EXPECT_DOUBLE_EQ(bank.resolution_m(), res);
      EXPECT_EQ(bank.hand(), hand);
      // The whole hand fits at the largest opening: nothing is clipped.
      const TemplatePair t = bank.render({hand.openingMax_m(), 0.7});
      EXPECT_EQ(t.contact.rows, bank.size_px());
      EXPECT_EQ(t.contact.cols, bank.size_px());
      EXPECT_EQ(t.contact.type(), CV_32F);
      EXPECT_EQ(t.collision.type(), CV_32F);
      for (int i = 0; i < bank.size_px(); ++i) {
        for (const cv::Mat* m : {&t.contact, &t.collision}) {
          EXPECT_EQ(m->at<float>(0, i), 0.0f);
          EXPECT_EQ(m->at<float>(i, 0), 0.0f);
          EXPECT_EQ(m->at<float>(bank.size_px() - 1, i), 0.0f);
          EXPECT_EQ(m->at<float>(i, bank.size_px() - 1), 0.0f);
        }
      }
    }
  }
}

TEST(TemplateBank, RejectsBadResolutionAndHugeTemplates) {
  const HandModel hand = HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  for (double res : {0.0, -0.001, std::nan(""), static_cast<double>(INFINITY)}) {
    try {
      TemplateBank bank(hand, res);
      ADD_FAILURE() << "no throw for " << res;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("resolution_m"), std::string::npos) << e.what();
    }
  }
  // 41 mm radius at 10 µm/cell: ~8200 px.
  try {
    TemplateBank bank(hand, 1e-5);
    ADD_FAILURE() << "no throw for a huge template";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("4097"), std::string::npos) << e.what();
  }
  // Just under the limit is accepted: R = ceil(r/res) + 1 = 2048.
  const double res = hand.maxRadius_m() / 2046.5;
  EXPECT_EQ(TemplateBank(hand, res).size_px(), 4097);
  EXPECT_THROW(TemplateBank(hand, hand.maxRadius_m() / 2047.5), std::invalid_argument);
}

TEST(TemplateBank, RejectsNonFiniteState) {
  const TemplateBank bank(HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03), 0.001);
  EXPECT_THROW(bank.render({std::nan(""), 0.0}), std::invalid_argument);
  EXPECT_THROW(bank.render({0.04, static_cast<double>(INFINITY)}), std::invalid_argument);
}

TEST(TemplateBank, CoverageEqualsPolygonArea) {
  std::mt19937 rng(5);
  for (const auto& hand : allHands()) {
    std::uniform_real_distribution<double> ud(hand.openingMin_m(), hand.openingMax_m()),
        ut(-kPi, kPi);
    for (double res : {0.001, 0.0013}) {
      const TemplateBank bank(hand, res);
      for (int trial = 0; trial < 15; ++trial) {
        const HandState s{ud(rng), ut(rng)};
        const TemplatePair t = bank.render(s);
        const double contact_area = graspability::polygonArea(hand.contactPolygon(s)) / (res * res);
        EXPECT_NEAR(sum(t.contact), contact_area, 1e-4 * contact_area) << hand.typeName();
        double fingers_area = 0;  // fingers do not overlap at openings > 0
        for (const auto& p : hand.fingerPolygons(s))
          fingers_area += std::abs(graspability::polygonArea(p));
        fingers_area /= res * res;
        EXPECT_NEAR(sum(t.collision), fingers_area, 1e-4 * fingers_area) << hand.typeName();
        double lo, hi;
        cv::minMaxLoc(t.collision, &lo, &hi);
        EXPECT_GE(lo, 0.0);
        EXPECT_LE(hi, 1.0);
        cv::minMaxLoc(t.contact, &lo, &hi);
        EXPECT_GE(lo, 0.0);
        EXPECT_LE(hi, 1.0);
        EXPECT_FLOAT_EQ(static_cast<float>(hi), 1.0f);  // the interior is fully covered
      }
    }
  }
}

TEST(TemplateBank, CentreAndAxes) {
  const HandModel hand = HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  const double res = 0.001;
  const TemplateBank bank(hand, res);
  const int R = bank.radius_px();
  const double d = 0.04;
  auto centroid = [](const cv::Mat& m, int col_lo, int col_hi, int row_lo, int row_hi) {
    double w = 0, cx = 0, cy = 0;
    for (int r = row_lo; r <= row_hi; ++r) {
      for (int c = col_lo; c <= col_hi; ++c) {
        const double v = m.at<float>(r, c);
        w += v;
        cx += v * c;
        cy += v * r;
      }
    }
    return cv::Vec3d(w, cx / w, cy / w);
  };
  const int last = bank.size_px() - 1;
  {  // θ = 0: fingers left and right of the centre pixel, in columns.
    const TemplatePair t = bank.render({d, 0.0});
    EXPECT_FLOAT_EQ(t.contact.at<float>(R, R), 1.0f);
    EXPECT_FLOAT_EQ(t.collision.at<float>(R, R), 0.0f);
    const cv::Vec3d right = centroid(t.collision, R + 1, last, 0, last);
    const cv::Vec3d left = centroid(t.collision, 0, R - 1, 0, last);
    const double offset_px = (d / 2 + 0.005) / res;  // finger centre at d/2 + w/2
    EXPECT_NEAR(right[0], 200, 1e-3);
    EXPECT_NEAR(left[0], 200, 1e-3);
    EXPECT_NEAR(right[1], R + offset_px, 1e-4);
    EXPECT_NEAR(left[1], R - offset_px, 1e-4);
    EXPECT_NEAR(right[2], R, 1e-4);
    EXPECT_NEAR(left[2], R, 1e-4);
    // Contact: d wide in columns, b high in rows, centred on (R, R).
    const cv::Vec3d c = centroid(t.contact, 0, last, 0, last);
    EXPECT_NEAR(c[1], R, 1e-4);
    EXPECT_NEAR(c[2], R, 1e-4);
    EXPECT_FLOAT_EQ(t.contact.at<float>(R, R + 19), 1.0f);
    EXPECT_FLOAT_EQ(t.contact.at<float>(R, R + 21), 0.0f);
    EXPECT_NEAR(t.contact.at<float>(R, R + 20), 0.5f, 1e-6);  // edge at x = d/2 = 20 px
    EXPECT_NEAR(t.contact.at<float>(R + 10, R), 0.5f, 1e-6);  // edge at y = b/2 = 10 px
    EXPECT_FLOAT_EQ(t.contact.at<float>(R + 11, R), 0.0f);
  }
  {  // θ = 90°: fingers above and below the centre, in rows; finger 0 at +y (larger rows).
    const TemplatePair t = bank.render({d, kPi / 2});
    const cv::Vec3d below = centroid(t.collision, 0, last, R + 1, last);
    const cv::Vec3d above = centroid(t.collision, 0, last, 0, R - 1);
    const double offset_px = (d / 2 + 0.005) / res;
    EXPECT_NEAR(below[0], 200, 1e-3);
    EXPECT_NEAR(above[0], 200, 1e-3);
    EXPECT_NEAR(below[2], R + offset_px, 1e-4);
    EXPECT_NEAR(above[2], R - offset_px, 1e-4);
    EXPECT_NEAR(below[1], R, 1e-4);
    EXPECT_NEAR(above[1], R, 1e-4);
    EXPECT_NEAR(t.contact.at<float>(R + 20, R), 0.5f, 1e-6);
    EXPECT_NEAR(t.contact.at<float>(R, R + 10), 0.5f, 1e-6);
  }
  {  // Finger 0 alone (one-finger polygon hand): at θ = 90° it lies at +y, i.e. below (larger
     // rows).
    const HandModel one = HandModel::polygon(
        {graspability::Finger{0.0, {{0, -0.005}, {0.01, -0.005}, {0.01, 0.005}, {0, 0.005}}, 0.01}},
        0.02, 0.06, 0.03, 2 * kPi);
    const TemplateBank b1(one, res);
    const TemplatePair t = b1.render({d, kPi / 2});
    const int R1 = b1.radius_px(), last1 = b1.size_px() - 1;
    EXPECT_NEAR(centroid(t.collision, 0, last1, 0, last1)[2], R1 + (d / 2 + 0.005) / res, 1e-4);
    EXPECT_NEAR(centroid(t.collision, 0, last1, 0, last1)[1], R1, 1e-4);
  }
}

TEST(TemplateBank, SymmetricStatesGiveTheSameTemplates) {
  std::mt19937 rng(9);
  for (const auto& hand : allHands()) {
    const TemplateBank bank(hand, 0.001);
    const double P = hand.symmetryPeriod_rad();
    std::uniform_real_distribution<double> ud(hand.openingMin_m(), hand.openingMax_m()),
        ut(0, 2 * kPi);
    for (int trial = 0; trial < 5; ++trial) {
      const HandState s{ud(rng), ut(rng)};
      const TemplatePair a = bank.render(s), b = bank.render({s.opening_width_m, s.angle_rad + P}),
                         c = bank.render({s.opening_width_m, s.angle_rad - 2 * P});
      EXPECT_LT(cv::norm(a.contact, b.contact, cv::NORM_INF), 1e-6) << hand.typeName();
      EXPECT_LT(cv::norm(a.collision, b.collision, cv::NORM_INF), 1e-6) << hand.typeName();
      EXPECT_LT(cv::norm(a.contact, c.contact, cv::NORM_INF), 1e-6) << hand.typeName();
      EXPECT_LT(cv::norm(a.collision, c.collision, cv::NORM_INF), 1e-6) << hand.typeName();
      // Half the period is not a symmetry: the templates differ.
      const TemplatePair h = bank.render({s.opening_width_m, s.angle_rad + P / 2});
      EXPECT_GT(cv::norm(a.collision, h.collision, cv::NORM_L1), 10.0) << hand.typeName();
    }
  }
}

TEST(TemplateBank, ContinuousInOpeningWidth) {
  const HandModel hand = HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  const double res = 0.001;
  const TemplateBank bank(hand, res);
  for (double theta : {0.0, 0.37, 1.2}) {
    for (double delta : {1e-4, 1e-5, 1e-6}) {
      const TemplatePair a = bank.render({0.0333, theta}), b = bank.render({0.0333 + delta, theta});
      // The gap grows monotonically: the L1 change is exactly the added area δ·b.
      EXPECT_NEAR(l1(a.contact, b.contact), delta * 0.02 / (res * res),
                  2e-3 * delta * 0.02 / (res * res) + 1e-4);
      EXPECT_NEAR(sum(b.contact) - sum(a.contact), delta * 0.02 / (res * res),
                  2e-3 * delta * 0.02 / (res * res) + 1e-4);
      // Each finger moves by δ/2: at most 2 fingers × 2 sides × b·δ/2 of area changes hands.
      const double bound = 2 * 2 * 0.02 * (delta / 2) / (res * res);
      EXPECT_LE(l1(a.collision, b.collision), bound * 1.001 + 1e-4);
      EXPECT_GT(l1(a.collision, b.collision), 0.0);
    }
  }
}

TEST(TemplateBank, ContinuousInAngle) {
  for (const auto& hand : allHands()) {
    const double res = 0.001;
    const TemplateBank bank(hand, res);
    const HandState s{0.041, 0.23};
    const TemplatePair a = bank.render(s);
    double previous = 0;
    for (double eps : {1e-3, 5e-4, 2.5e-4}) {
      const TemplatePair b = bank.render({s.opening_width_m, s.angle_rad + eps});
      const double change = l1(a.collision, b.collision) + l1(a.contact, b.contact);
      // Rotating by ε sweeps at most ε·r_max per unit of boundary length.
      double perimeter = 0;
      for (const auto& p : hand.fingerPolygons(s)) {
        for (std::size_t i = 0; i < p.size(); ++i)
          perimeter += (p[i] - p[(i + 1) % p.size()]).norm();
      }
      const auto c = hand.contactPolygon(s);
      for (std::size_t i = 0; i < c.size(); ++i) perimeter += (c[i] - c[(i + 1) % c.size()]).norm();
      EXPECT_LE(change, eps * hand.maxRadius_m() * perimeter / (res * res)) << hand.typeName();
      EXPECT_GT(change, 0.0);
      if (previous > 0) {
        EXPECT_NEAR(change / previous, 0.5, 0.1) << hand.typeName();  // linear in ε
      }
      previous = change;
    }
  }
}

TEST(TemplateBank, RenderIntoReusesBuffers) {
  const HandModel hand = HandModel::threeFinger(0.01, 0.015, 0.02, 0.06, 0.03);
  const TemplateBank bank(hand, 0.001);
  cv::Mat contact(bank.size_px(), bank.size_px(), CV_32F, cv::Scalar(7)), collision;
  const uchar* data = contact.data;
  const HandState s{0.03, 0.5};
  bank.render(s, contact, collision);
  EXPECT_EQ(contact.data, data);  // same size and type: not re-allocated
  const TemplatePair ref = bank.render(s);
  EXPECT_EQ(cv::norm(contact, ref.contact, cv::NORM_INF), 0.0);  // old contents cleared
  EXPECT_EQ(cv::norm(collision, ref.collision, cv::NORM_INF), 0.0);
  cv::Mat wrong(3, 3, CV_8U, cv::Scalar(1));
  bank.render(s, wrong, collision);
  EXPECT_EQ(wrong.type(), CV_32F);
  EXPECT_EQ(wrong.rows, bank.size_px());
  EXPECT_EQ(cv::norm(wrong, ref.contact, cv::NORM_INF), 0.0);
}

TEST(TemplateBank, ManyRendersAreConsistent) {
  // A dense (d, θ) sweep: every template keeps its exact area (a smoke test of
  // the rasteriser over thousands of states; no timing assertion).
  const HandModel hand = HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  const TemplateBank bank(hand, 0.001);
  cv::Mat contact, collision;
  double worst = 0;
  for (int di = 0; di <= 40; di += 2) {
    for (int a = 0; a < 180; a += 3) {
      const HandState s{0.02 + di * 0.001, a * kPi / 180};
      bank.render(s, contact, collision);
      worst = std::max(worst, std::abs(sum(contact) - s.opening_width_m * 0.02 * 1e6) /
                                  (s.opening_width_m * 0.02 * 1e6));
      worst = std::max(worst, std::abs(sum(collision) - 400.0) / 400.0);
    }
  }
  EXPECT_LT(worst, 1e-4);
}

}  // namespace
