// Tests of the FFT correlator (src/search/fft_correlator.h) and the exact FGE engine.

#include "search/evaluator.h"
#include <graspability/hand/hand_model.h>
#include <graspability/scene/height_map.h>
#include <graspability/templates/template_bank.h>

#include "../src/search/fft_correlator.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <thread>
#include <tuple>
#include <vector>

using graspability::detail::FftCorrelator;
using graspability::detail::fftFriendlySize;
namespace gr = graspability;

namespace {

cv::Mat randomImage(int rows, int cols, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  cv::Mat m(rows, cols, CV_32F);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) m.at<float>(r, c) = u(rng);
  }
  return m;
}

/// out(r, c) = Σ t(i, j) img(r + i, c + j), valid part, in double.
cv::Mat bruteCorrelate(const cv::Mat& img, const cv::Mat& t) {
  const int s = t.rows;
  cv::Mat out(img.rows - s + 1, img.cols - s + 1, CV_64F);
  for (int r = 0; r < out.rows; ++r) {
    for (int c = 0; c < out.cols; ++c) {
      double sum = 0;
      for (int i = 0; i < s; ++i) {
        for (int j = 0; j < s; ++j) sum += double(t.at<float>(i, j)) * img.at<float>(r + i, c + j);
      }
      out.at<double>(r, c) = sum;
    }
  }
  return out;
}

double maxAbsDiff(const cv::Mat& a32, const cv::Mat& b64) {
  double worst = 0;
  for (int r = 0; r < a32.rows; ++r) {
    for (int c = 0; c < a32.cols; ++c) {
      worst = std::max(worst, std::abs(double(a32.at<float>(r, c)) - b64.at<double>(r, c)));
    }
  }
  return worst;
}

}  // namespace

TEST(FftFriendlySize, SmallestSmoothMultipleOf16NotBelow) {
  EXPECT_EQ(fftFriendlySize(1), 16);
  EXPECT_EQ(fftFriendlySize(17), 32);
  EXPECT_EQ(fftFriendlySize(340), 384);  // not 343 = 7^3: FFTW is slow on it
  EXPECT_EQ(fftFriendlySize(353), 384);
  EXPECT_EQ(fftFriendlySize(369), 384);
  EXPECT_EQ(fftFriendlySize(476), 480);
  auto qualifies = [](int m) {
    if (m % 16 != 0) return false;
    for (int p : {2, 3, 5}) {
      while (m % p == 0) m /= p;
    }
    return m == 1;
  };
  for (int n = 1; n < 2000; ++n) {
    const int m = fftFriendlySize(n);
    ASSERT_GE(m, n);
    ASSERT_TRUE(qualifies(m)) << m;
    for (int q = n; q < m; ++q) ASSERT_FALSE(qualifies(q)) << q;  // nothing smaller qualifies
  }
  EXPECT_THROW(fftFriendlySize(0), std::invalid_argument);
}

TEST(FftCorrelator, MatchesBruteForceOnRandomImages) {
  std::mt19937 rng(12345);
  // (rows, cols, S): odd and even sizes, primes, template = whole image, S = 1.
  const std::vector<std::tuple<int, int, int>> cases = {{17, 23, 5}, {40, 31, 11}, {9, 9, 9},
                                                        {13, 50, 1}, {61, 47, 21}, {32, 33, 7}};
  for (const auto& [rows, cols, s] : cases) {
    const cv::Mat img = randomImage(rows, cols, rng);
    const cv::Mat tmpl = randomImage(s, s, rng);
    FftCorrelator corr(img.size(), s);
    EXPECT_GE(corr.fftRows(), rows);
    EXPECT_GE(corr.fftCols(), cols);
    EXPECT_EQ(corr.validSize(), cv::Size(cols - s + 1, rows - s + 1));
    FftCorrelator::Spectrum a, b;
    corr.transformImage(img, a);
    corr.transformTemplate(tmpl, b);
    EXPECT_EQ(a.size(), corr.spectrumSize());
    cv::Mat out;
    corr.correlate(a, b, out);
    ASSERT_EQ(out.type(), CV_32F);
    ASSERT_EQ(out.size(), corr.validSize());
    const cv::Mat ref = bruteCorrelate(img, tmpl);
    // Values are up to S² ≈ 441 · 0.25; float FFT error is far below 1e-3 relative.
    EXPECT_LT(maxAbsDiff(out, ref), 2e-3 * (1 + s * s * 0.25)) << rows << "x" << cols << " S=" << s;
  }
}

TEST(FftCorrelator, SpectraAreLinearAndInverseValidMatches) {
  std::mt19937 rng(7);
  const cv::Mat img = randomImage(30, 26, rng);
  const cv::Mat t1 = randomImage(7, 7, rng), t2 = randomImage(7, 7, rng);
  FftCorrelator corr(img.size(), 7);
  FftCorrelator::Spectrum si, s1, s2;
  corr.transformImage(img, si);
  corr.transformTemplate(t1, s1);
  corr.transformTemplate(t2, s2);
  // Product spectrum of (0.3 t1 − 2 t2), inverted by hand.
  FftCorrelator::Spectrum prod(corr.spectrumSize());
  for (std::size_t i = 0; i < prod.size(); ++i) prod[i] = si[i] * (0.3f * s1[i] - 2.0f * s2[i]);
  cv::Mat out;
  corr.inverseValid(prod, out);
  const cv::Mat ref = bruteCorrelate(img, cv::Mat(0.3 * t1 - 2.0 * t2));
  EXPECT_LT(maxAbsDiff(out, ref), 1e-3);
}

TEST(FftCorrelator, ConcurrentCorrelationsAgree) {
  std::mt19937 rng(99);
  const cv::Mat img = randomImage(64, 57, rng);
  std::vector<cv::Mat> tmpls;
  for (int i = 0; i < 8; ++i) tmpls.push_back(randomImage(9, 9, rng));
  FftCorrelator corr(img.size(), 9);
  FftCorrelator::Spectrum si;
  corr.transformImage(img, si);
  std::vector<cv::Mat> serial(tmpls.size()), parallel(tmpls.size());
  for (std::size_t i = 0; i < tmpls.size(); ++i) {
    FftCorrelator::Spectrum st;
    corr.transformTemplate(tmpls[i], st);
    corr.correlate(si, st, serial[i]);
  }
  std::vector<std::thread> pool;
  for (int t = 0; t < 4; ++t) {
    pool.emplace_back([&, t]() {
      for (std::size_t i = t; i < tmpls.size(); i += 4) {
        FftCorrelator::Spectrum st;
        corr.transformTemplate(tmpls[i], st);
        corr.correlate(si, st, parallel[i]);
      }
    });
  }
  for (auto& th : pool) th.join();
  for (std::size_t i = 0; i < tmpls.size(); ++i) {
    EXPECT_EQ(cv::norm(serial[i], parallel[i], cv::NORM_INF), 0.0) << i;
  }
}

TEST(FftCorrelator, RejectsBadSizes) {
  EXPECT_THROW(FftCorrelator(cv::Size(10, 10), 0), std::invalid_argument);
  EXPECT_THROW(FftCorrelator(cv::Size(10, 4), 5), std::invalid_argument);
  EXPECT_THROW(FftCorrelator(cv::Size(3, 10), 5), std::invalid_argument);
  FftCorrelator corr(cv::Size(12, 10), 5);
  FftCorrelator::Spectrum s;
  EXPECT_THROW(corr.transformImage(cv::Mat::zeros(10, 11, CV_32F), s), std::invalid_argument);
  EXPECT_THROW(corr.transformImage(cv::Mat::zeros(10, 12, CV_64F), s), std::invalid_argument);
  EXPECT_THROW(corr.transformTemplate(cv::Mat::zeros(5, 4, CV_32F), s), std::invalid_argument);
  FftCorrelator::Spectrum good, bad(3);
  corr.transformImage(cv::Mat::zeros(10, 12, CV_32F), good);
  cv::Mat out;
  EXPECT_THROW(corr.correlate(good, bad, out), std::invalid_argument);
  EXPECT_THROW(corr.inverseValid(bad, out), std::invalid_argument);
}

namespace {

/// A small random height map: blocks of random height on a floor, some unknown cells.
gr::HeightMap randomHeightMap(int rows, int cols, double res, std::mt19937& rng) {
  gr::HeightMap map;
  map.frame.resolution_m = res;
  map.height_m = cv::Mat(rows, cols, CV_32F, cv::Scalar(0.0f));
  std::uniform_int_distribution<int> rr(0, rows - 1), cc(0, cols - 1), len(2, 8);
  std::uniform_real_distribution<float> hh(0.005f, 0.04f);
  for (int b = 0; b < 10; ++b) {
    const int r0 = rr(rng), c0 = cc(rng), h = len(rng), w = len(rng);
    const float z = hh(rng);
    for (int r = r0; r < std::min(rows, r0 + h); ++r) {
      for (int c = c0; c < std::min(cols, c0 + w); ++c) map.height_m.at<float>(r, c) = z;
    }
  }
  for (int k = 0; k < 15; ++k)
    map.height_m.at<float>(rr(rng), cc(rng)) = std::numeric_limits<float>::quiet_NaN();
  return map;
}

/// Direct FGE responses from the map (no padding tricks): template pixel (i, j)
/// lies on map cell (r + i − R, c + j − R); outside the map contact 0, collision `outside`.
void directResponses(const gr::HeightMap& map, const gr::TemplatePair& tp, int radius, double level,
                     double w, bool unknown_is_obstacle, cv::Mat& t_out, cv::Mat& c_out) {
  t_out.create(map.rows(), map.cols(), CV_64F);
  c_out.create(map.rows(), map.cols(), CV_64F);
  const int s = 2 * radius + 1;
  for (int r = 0; r < map.rows(); ++r) {
    for (int c = 0; c < map.cols(); ++c) {
      double t = 0, col = 0;
      for (int i = 0; i < s; ++i) {
        for (int j = 0; j < s; ++j) {
          const int mr = r + i - radius, mc = c + j - radius;
          double ot = 0, oc = unknown_is_obstacle ? 1 : 0;
          if (mr >= 0 && mr < map.rows() && mc >= 0 && mc < map.cols()) {
            const float o = map.height_m.at<float>(mr, mc);
            if (std::isfinite(o)) {
              ot = o >= level ? 1 : 0;
              oc = o >= level - w ? 1 : 0;
            }
          }
          t += tp.contact.at<float>(i, j) * ot;
          col += tp.collision.at<float>(i, j) * oc;
        }
      }
      t_out.at<double>(r, c) = t;
      c_out.at<double>(r, c) = col;
    }
  }
}

}  // namespace

TEST(ExactEngine, MatchesDirectCorrelationOfRenderedTemplates) {
  std::mt19937 rng(2024);
  const double res = 0.002;
  const auto hand = gr::HandModel::parallel(0.004, 0.006, 0.008, 0.016, 0.01);
  const gr::HeightMap map = randomHeightMap(23, 29, res, rng);
  auto engine = gr::makeExactEngine(hand, res);
  EXPECT_EQ(engine->name(), "exact");
  EXPECT_DOUBLE_EQ(engine->resolution_m(), res);
  const gr::TemplateBank bank(hand, res);
  ASSERT_EQ(engine->padPx(), bank.radius_px());
  const int radius = engine->padPx();
  const double w = hand.insertionDepth_m();
  const std::vector<double> levels = {0.03, 0.012};
  for (bool unknown_is_obstacle : {true, false}) {
    std::vector<gr::LevelMasks> masks;
    for (double h : levels)
      masks.push_back(gr::makeLevelMasks(map, h, w, radius, unknown_is_obstacle));
    engine->setLevels(masks);
    for (const gr::HandState state :
         {gr::HandState{0.008, 0.0}, gr::HandState{0.013, 0.7}, gr::HandState{0.016, 2.9}}) {
      const gr::TemplatePair tp = bank.render(state);
      EXPECT_NEAR(engine->contactArea(state), cv::sum(tp.contact)[0], 1e-9);
      int calls = 0;
      engine->responses(state, [&](int k, const cv::Mat& t, const cv::Mat& c) {
        ++calls;
        ASSERT_GE(k, 0);
        ASSERT_LT(k, static_cast<int>(levels.size()));
        ASSERT_EQ(t.size(), map.height_m.size());
        ASSERT_EQ(c.size(), map.height_m.size());
        ASSERT_EQ(t.type(), CV_32F);
        cv::Mat t_ref, c_ref;
        directResponses(map, tp, radius, levels[k], w, unknown_is_obstacle, t_ref, c_ref);
        EXPECT_LT(maxAbsDiff(t, t_ref), 1e-3) << "level " << k;
        EXPECT_LT(maxAbsDiff(c, c_ref), 1e-3) << "level " << k;
        // Not trivially zero: the collision map sees obstacles somewhere.
        EXPECT_GT(cv::norm(c_ref, cv::NORM_INF), 1.0);
        if (k == 1) {
          EXPECT_GT(cv::norm(t_ref, cv::NORM_INF), 1.0);
        }
      });
      EXPECT_EQ(calls, static_cast<int>(levels.size()));
    }
  }
}

TEST(ExactEngine, ResponsesIdenticalFromSeveralThreads) {
  std::mt19937 rng(5);
  const double res = 0.002;
  const auto hand = gr::HandModel::parallel(0.004, 0.006, 0.008, 0.016, 0.01);
  const gr::HeightMap map = randomHeightMap(40, 36, res, rng);
  auto engine = gr::makeExactEngine(hand, res);
  std::vector<gr::LevelMasks> masks = {
      gr::makeLevelMasks(map, 0.02, hand.insertionDepth_m(), engine->padPx(), true),
      gr::makeLevelMasks(map, 0.01, hand.insertionDepth_m(), engine->padPx(), true)};
  engine->setLevels(masks);
  std::vector<gr::HandState> states;
  for (int i = 0; i < 12; ++i) states.push_back({0.008 + 0.0005 * i, 0.25 * i});
  auto run = [&](const gr::HandState& s, std::vector<cv::Mat>& out) {
    out.assign(4, cv::Mat());
    engine->responses(s, [&](int k, const cv::Mat& t, const cv::Mat& c) {
      out[2 * k] = t.clone();
      out[2 * k + 1] = c.clone();
    });
  };
  std::vector<std::vector<cv::Mat>> serial(states.size()), parallel(states.size());
  for (std::size_t i = 0; i < states.size(); ++i) run(states[i], serial[i]);
  std::vector<std::thread> pool;
  for (int t = 0; t < 3; ++t) {
    pool.emplace_back([&, t]() {
      for (std::size_t i = t; i < states.size(); i += 3) run(states[i], parallel[i]);
    });
  }
  for (auto& th : pool) th.join();
  for (std::size_t i = 0; i < states.size(); ++i) {
    for (int k = 0; k < 4; ++k) {
      ASSERT_FALSE(parallel[i][k].empty());
      EXPECT_EQ(cv::norm(serial[i][k], parallel[i][k], cv::NORM_INF), 0.0) << i << " " << k;
    }
  }
}

TEST(ExactEngine, SetLevelsRejectsBadMasks) {
  const double res = 0.002;
  const auto hand = gr::HandModel::parallel(0.004, 0.006, 0.008, 0.016, 0.01);
  auto engine = gr::makeExactEngine(hand, res);
  const int s = 2 * engine->padPx() + 1;
  gr::LevelMasks good{0.0, cv::Mat::zeros(s + 3, s + 4, CV_32F),
                      cv::Mat::zeros(s + 3, s + 4, CV_32F)};
  gr::LevelMasks other_size{0.0, cv::Mat::zeros(s + 4, s + 4, CV_32F),
                            cv::Mat::zeros(s + 4, s + 4, CV_32F)};
  gr::LevelMasks mismatched{0.0, cv::Mat::zeros(s + 3, s + 4, CV_32F),
                            cv::Mat::zeros(s + 4, s + 4, CV_32F)};
  gr::LevelMasks wrong_type{0.0, cv::Mat::zeros(s + 3, s + 4, CV_8U),
                            cv::Mat::zeros(s + 3, s + 4, CV_8U)};
  gr::LevelMasks too_small{0.0, cv::Mat::zeros(s - 1, s + 4, CV_32F),
                           cv::Mat::zeros(s - 1, s + 4, CV_32F)};
  EXPECT_THROW(engine->setLevels({good, other_size}), std::invalid_argument);
  EXPECT_THROW(engine->setLevels({mismatched}), std::invalid_argument);
  EXPECT_THROW(engine->setLevels({wrong_type}), std::invalid_argument);
  EXPECT_THROW(engine->setLevels({too_small}), std::invalid_argument);
  EXPECT_NO_THROW(engine->setLevels({good}));
  int calls = 0;
  engine->responses({0.01, 0.0}, [&](int, const cv::Mat& t, const cv::Mat& c) {
    ++calls;
    EXPECT_EQ(t.size(), cv::Size(4 + 1, 3 + 1));
    EXPECT_EQ(cv::norm(t, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(c, cv::NORM_INF), 0.0);
  });
  EXPECT_EQ(calls, 1);
  engine->setLevels({});
  calls = 0;
  engine->responses({0.01, 0.0}, [&](int, const cv::Mat&, const cv::Mat&) { ++calls; });
  EXPECT_EQ(calls, 0);
  EXPECT_THROW(gr::makeExactEngine(hand, 0.0), std::invalid_argument);
  EXPECT_THROW(gr::makeExactEngine(hand, -1.0), std::invalid_argument);
}
