// Tests of eigenfunction.h: grid, bilinear and continuous (eq. 8) models of
// δ_i(d, θ), checked against functions with known values, and against
// templates rendered directly at states off the training grid.

#include <graspability/eigen/eigen_bank.h>
#include <graspability/eigen/eigenfunction.h>
#include <graspability/templates/template_bank.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace g = graspability;

namespace {

g::TrainingGrid makeGrid(int n_widths, int n_angles, double period_rad = M_PI) {
  g::TrainingGrid grid;
  grid.width_min_m = 0.02;
  grid.n_widths = n_widths;
  grid.width_step_m = n_widths > 1 ? 0.04 / (n_widths - 1) : 0.0;
  grid.period_rad = period_rad;
  grid.n_angles = n_angles;
  grid.angle_step_rad = period_rad / n_angles;
  return grid;
}

using Fn = std::function<double(int row, double d_m, double theta_rad)>;

/// delta(i, s) = f(i, d_a, θ_b) for state s = a·n_angles + b.
Eigen::MatrixXf sample(const g::TrainingGrid& grid, int rows, const Fn& f) {
  Eigen::MatrixXf delta(rows, grid.states());
  for (int i = 0; i < rows; ++i)
    for (int a = 0; a < grid.n_widths; ++a)
      for (int b = 0; b < grid.n_angles; ++b)
        delta(i, a * grid.n_angles + b) =
            static_cast<float>(f(i, grid.width_m(a), grid.angle_rad(b)));
  return delta;
}

double legendre3(double x) { return 0.5 * (5 * x * x * x - 3 * x); }

}  // namespace

TEST(EigenfunctionKind, NamesRoundTrip) {
  for (auto kind : {g::EigenfunctionKind::Grid, g::EigenfunctionKind::Bilinear,
                    g::EigenfunctionKind::Continuous}) {
    EXPECT_EQ(g::eigenfunctionKindFromString(g::toString(kind)), kind);
  }
  EXPECT_EQ(g::eigenfunctionKindFromString("linear"), g::EigenfunctionKind::Bilinear);
  EXPECT_EQ(g::eigenfunctionKindFromString("fit"), g::EigenfunctionKind::Continuous);
  try {
    g::eigenfunctionKindFromString("cubic");
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cubic"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("bilinear"), std::string::npos);
  }
}

TEST(GridModel, NearestTrainingStateWithPeriodicAngles) {
  const g::TrainingGrid grid = makeGrid(5, 12);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXf delta(3, grid.states());
  for (int i = 0; i < delta.size(); ++i) delta.data()[i] = static_cast<float>(u(rng));
  const auto model = g::makeEigenfunctionModel(g::EigenfunctionKind::Grid, delta, grid);
  EXPECT_EQ(model->kind(), g::EigenfunctionKind::Grid);
  EXPECT_EQ(model->count(), 3);
  Eigen::VectorXf out;
  const double step = grid.angle_step_rad;
  for (int a = 0; a < grid.n_widths; ++a) {
    for (int b = 0; b < grid.n_angles; ++b) {
      const int s = a * grid.n_angles + b;
      model->evaluate(grid.width_m(a), grid.angle_rad(b), out);
      EXPECT_EQ(out, delta.col(s));
      // Within half a step it snaps to the same state; one period later as well.
      model->evaluate(grid.width_m(a) + 0.4 * grid.width_step_m, grid.angle_rad(b) - 0.4 * step,
                      out);
      EXPECT_EQ(out, delta.col(s));
      model->evaluate(grid.width_m(a), grid.angle_rad(b) + 3 * M_PI, out);
      EXPECT_EQ(out, delta.col(s));
    }
  }
  // Just below the period wraps to angle 0; widths beyond the range clamp.
  model->evaluate(0.02, M_PI - 0.1 * step, out);
  EXPECT_EQ(out, delta.col(0));
  model->evaluate(1.0, 0.0, out);
  EXPECT_EQ(out, delta.col((grid.n_widths - 1) * grid.n_angles));
  model->evaluate(-1.0, -step, out);
  EXPECT_EQ(out, delta.col(grid.n_angles - 1));
}

TEST(BilinearModel, InterpolatesLinearlyAndPeriodically) {
  const g::TrainingGrid grid = makeGrid(5, 12);
  // Values that are linear in d for fixed θ; in θ, any values (periodic).
  const Fn f = [](int i, double d, double t) {
    return (i + 1) * (3.0 + 50.0 * d) * std::cos(2 * t + i);
  };
  const Eigen::MatrixXf delta = sample(grid, 2, f);
  const auto model = g::makeEigenfunctionModel(g::EigenfunctionKind::Bilinear, delta, grid);
  Eigen::VectorXf out;
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> ud(0.02, 0.06), ut(-4.0, 4.0);
  for (int k = 0; k < 200; ++k) {
    const double d = ud(rng), t = ut(rng);
    model->evaluate(d, t, out);
    // Brute force: the two neighbouring angles on the periodic grid.
    double tw = std::fmod(t, M_PI);
    if (tw < 0) tw += M_PI;
    const int b0 = static_cast<int>(std::floor(tw / grid.angle_step_rad)) % grid.n_angles;
    const double fb = tw / grid.angle_step_rad - std::floor(tw / grid.angle_step_rad);
    const double t0 = grid.angle_rad(b0), t1 = grid.angle_rad((b0 + 1) % grid.n_angles);
    for (int i = 0; i < 2; ++i) {
      const double expected = (1 - fb) * f(i, d, t0) + fb * f(i, d, t1);
      EXPECT_NEAR(out[i], expected, 1e-4 * (1 + std::abs(expected))) << "d " << d << " θ " << t;
    }
  }
  // Exact on the grid, clamped outside the width range.
  model->evaluate(grid.width_m(2), grid.angle_rad(5), out);
  EXPECT_NEAR(out[1], delta(1, 2 * grid.n_angles + 5), 1e-6);
  Eigen::VectorXf clamped;
  model->evaluate(0.5, 0.3, out);
  model->evaluate(0.06, 0.3, clamped);
  EXPECT_EQ(out, clamped);
}

TEST(ContinuousModel, ReproducesFunctionsInItsBasis) {
  const g::TrainingGrid grid = makeGrid(9, 36);
  // Degree ≤ 4 in d̂ and harmonics ≤ 5 of the period: inside the J = 4, K = 12 basis.
  const Fn f = [](int i, double d, double t) {
    const double x = (d - 0.04) / 0.02;  // d̂
    return 1.0 + i + 0.5 * x - 0.3 * legendre3(x) * std::cos(2 * t) +
           0.2 * x * x * std::sin(10 * t + i) + 0.1 * std::cos(6 * t);
  };
  const Eigen::MatrixXf delta = sample(grid, 3, f);
  double rms = -1;
  const auto model =
      g::makeEigenfunctionModel(g::EigenfunctionKind::Continuous, delta, grid, 4, 12, &rms);
  EXPECT_EQ(model->kind(), g::EigenfunctionKind::Continuous);
  EXPECT_EQ(model->count(), 3);
  EXPECT_LT(rms, 1e-5);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ud(0.02, 0.06), ut(-3.0, 7.0);
  Eigen::VectorXf out;
  for (int k = 0; k < 100; ++k) {
    const double d = ud(rng), t = ut(rng);
    model->evaluate(d, t, out);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(out[i], f(i, d, t), 1e-4) << "d " << d << " θ " << t;
  }
  // A function outside the basis leaves a residual.
  const Fn rough = [](int, double d, double t) {
    return std::abs(std::sin(9 * t)) + (d > 0.041 ? 1 : 0);
  };
  double rough_rms = 0;
  g::makeEigenfunctionModel(g::EigenfunctionKind::Continuous, sample(grid, 1, rough), grid, 4, 12,
                            &rough_rms);
  EXPECT_GT(rough_rms, 1e-2);
}

TEST(ContinuousModel, PeriodIsTheHandSymmetry) {
  // 120° period (three-finger hand): a function of period 120° is fitted exactly
  // and the model repeats every 120°.
  const g::TrainingGrid grid = makeGrid(5, 24, 2 * M_PI / 3);
  const Fn f = [](int, double d, double t) {
    return d * 10 + std::sin(3 * t) + 0.5 * std::cos(6 * t);
  };
  const auto model =
      g::makeEigenfunctionModel(g::EigenfunctionKind::Continuous, sample(grid, 1, f), grid, 2, 4);
  Eigen::VectorXf a, b;
  for (double t : {0.1, 0.7, 1.9}) {
    model->evaluate(0.033, t, a);
    model->evaluate(0.033, t + 2 * M_PI / 3, b);
    EXPECT_NEAR(a[0], f(0, 0.033, t), 1e-4);
    EXPECT_NEAR(a[0], b[0], 1e-5);
  }
}

TEST(ContinuousModel, UnderdeterminedFitsAreRejected) {
  const Eigen::MatrixXf delta9x24 = Eigen::MatrixXf::Ones(2, 9 * 24);
  const g::TrainingGrid grid = makeGrid(9, 24, 2 * M_PI / 3);
  // K = 12 needs 25 angles: only 24 (5° over 120°).
  try {
    g::makeEigenfunctionModel(g::EigenfunctionKind::Continuous, delta9x24, grid, 4, 12);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("J = 4"), std::string::npos) << msg;
    EXPECT_NE(msg.find("K = 12"), std::string::npos) << msg;
    EXPECT_NE(msg.find("24 angles"), std::string::npos) << msg;
    EXPECT_NE(msg.find("9 widths"), std::string::npos) << msg;
  }
  // J = 4 needs 5 widths.
  const g::TrainingGrid narrow = makeGrid(3, 36);
  EXPECT_THROW(g::makeEigenfunctionModel(g::EigenfunctionKind::Continuous,
                                         Eigen::MatrixXf::Ones(1, 3 * 36), narrow, 4, 12),
               std::invalid_argument);
  // Automatic orders fit what the grid resolves (here J = 2, K = 11).
  int j = g::kAutoFitOrder, k = g::kAutoFitOrder;
  g::resolveFitOrders(makeGrid(3, 24), j, k);
  EXPECT_EQ(j, 2);
  EXPECT_EQ(k, 11);
  j = k = g::kAutoFitOrder;
  g::resolveFitOrders(makeGrid(9, 36), j, k);
  EXPECT_EQ(j, 6);
  EXPECT_EQ(k, 12);
  EXPECT_NO_THROW(g::makeEigenfunctionModel(g::EigenfunctionKind::Continuous, delta9x24, grid));
  // One width (fixed-opening hand): J = 0 is automatic, the model is constant in d.
  const g::TrainingGrid fixed = makeGrid(1, 36);
  const Fn f = [](int, double, double t) { return std::cos(2 * t); };
  const auto model =
      g::makeEigenfunctionModel(g::EigenfunctionKind::Continuous, sample(fixed, 1, f), fixed);
  Eigen::VectorXf out;
  model->evaluate(0.05, 0.3, out);
  EXPECT_NEAR(out[0], std::cos(0.6), 1e-4);
  // Bad orders.
  EXPECT_THROW(g::makeEigenfunctionModel(g::EigenfunctionKind::Continuous, delta9x24, grid, -2, 3),
               std::invalid_argument);
  EXPECT_THROW(
      g::makeEigenfunctionModel(g::EigenfunctionKind::Continuous, delta9x24, grid, 2, 1000),
      std::invalid_argument);
}

TEST(EigenfunctionModel, RejectsBadInput) {
  const g::TrainingGrid grid = makeGrid(5, 12);
  const Eigen::MatrixXf delta = Eigen::MatrixXf::Ones(2, grid.states());
  for (auto kind : {g::EigenfunctionKind::Grid, g::EigenfunctionKind::Bilinear,
                    g::EigenfunctionKind::Continuous}) {
    EXPECT_THROW(g::makeEigenfunctionModel(kind, Eigen::MatrixXf::Ones(2, 7), grid, 1, 1),
                 std::invalid_argument);
    Eigen::MatrixXf with_nan = delta;
    with_nan(1, 3) = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(g::makeEigenfunctionModel(kind, with_nan, grid, 1, 1), std::invalid_argument);
    g::TrainingGrid not_periodic = grid;
    not_periodic.angle_step_rad *= 0.9;
    EXPECT_THROW(g::makeEigenfunctionModel(kind, delta, not_periodic, 1, 1), std::invalid_argument);
    g::TrainingGrid no_step = grid;
    no_step.width_step_m = 0;
    EXPECT_THROW(g::makeEigenfunctionModel(kind, delta, no_step, 1, 1), std::invalid_argument);
    const auto model = g::makeEigenfunctionModel(kind, delta, grid, 1, 1);
    Eigen::VectorXf out;
    EXPECT_THROW(model->evaluate(std::numeric_limits<double>::quiet_NaN(), 0, out),
                 std::invalid_argument);
    EXPECT_THROW(model->evaluate(0.03, std::numeric_limits<double>::infinity(), out),
                 std::invalid_argument);
  }
  g::TrainingGrid empty = grid;
  empty.n_angles = 0;
  EXPECT_THROW(g::validateTrainingGrid(empty), std::invalid_argument);
}

// Templates rendered directly at states off the 5 mm / 5° training grid (e.g. d =
// 22.5 mm, θ = 2.5°), reconstructed from the kept eigen templates with each
// model's δ. The error splits orthogonally into the truncation part (common to
// all models: the template's distance from the span of the eigen templates)
// and the eigenfunction part |δ_model − Uᵀ H|, which is what the models differ in.
struct OffGridErrors {
  int count = 0;
  double model_bilinear = 0, model_fit = 0;  // RMS |δ − Uᵀ H|
  double total_bilinear = 0, total_fit = 0;  // RMS eq. 12
  double truncation = 0;                     // RMS |H − U Uᵀ H|
  double fit_rms = 0;                        // fit residual on the training grid
};

OffGridErrors offGridErrors(const g::HandModel& hand, double ratio, g::TemplateMatrix which,
                            unsigned seed) {
  g::EigenBankOptions options;  // 2 mm cells, 5 mm / 5° training grid
  options.contribution_ratio = ratio;
  const g::EigenBank bank = g::EigenBank::build(hand, options);
  const g::TemplateBank templates(hand, options.resolution_m);
  const double period = hand.symmetryPeriod_rad();
  std::vector<g::HandState> states = {{0.0225, 2.5 * M_PI / 180},
                                      {0.0325, 12.5 * M_PI / 180},
                                      {0.0475, 47.5 * M_PI / 180},
                                      {0.0575, 101.0 * M_PI / 180}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ud(0.02, 0.06), ut(0, period);
  for (int k = 0; k < 16; ++k) states.push_back({ud(rng), ut(rng)});

  const g::EigenSet& set = bank.set(which);
  const auto bilinear =
      g::makeEigenfunctionModel(g::EigenfunctionKind::Bilinear, set.delta, bank.grid());
  OffGridErrors e;
  e.count = set.count();
  const auto fit =
      g::makeEigenfunctionModel(g::EigenfunctionKind::Continuous, set.delta, bank.grid(),
                                g::kAutoFitOrder, g::kAutoFitOrder, &e.fit_rms);
  Eigen::VectorXf db, df;
  for (const g::HandState& s : states) {
    const g::TemplatePair p = templates.render(s);
    const cv::Mat& h = which == g::TemplateMatrix::Contact ? p.contact : p.collision;
    const Eigen::Map<const Eigen::VectorXf> hv(h.ptr<float>(), h.rows * h.cols);
    const Eigen::VectorXf projection = set.templates.transpose() * hv;
    bilinear->evaluate(s.opening_width_m, s.angle_rad, db);
    fit->evaluate(s.opening_width_m, s.angle_rad, df);
    e.model_bilinear += (db - projection).squaredNorm();
    e.model_fit += (df - projection).squaredNorm();
    e.total_bilinear += (hv - set.templates * db).squaredNorm();
    e.total_fit += (hv - set.templates * df).squaredNorm();
    e.truncation += (hv - set.templates * projection).squaredNorm();
  }
  const double n = static_cast<double>(states.size());
  for (double* v :
       {&e.model_bilinear, &e.model_fit, &e.total_bilinear, &e.total_fit, &e.truncation})
    *v = std::sqrt(*v / n);
  std::printf(
      "[ report ] %s %s, ratio %.2f, N = %d, %zu off-grid states: RMS eq. 12 error bilinear %.3f, "
      "continuous %.3f (truncation alone %.3f); eigenfunction error bilinear %.3f, continuous "
      "%.3f cells; fit RMS residual on the grid %.4f\n",
      hand.typeName().c_str(), which == g::TemplateMatrix::Contact ? "contact" : "collision", ratio,
      e.count, states.size(), e.total_bilinear, e.total_fit, e.truncation, e.model_bilinear,
      e.model_fit, e.fit_rms);
  return e;
}

// At the paper's ranks (40 % parallel, 50 % three-finger) the continuous fit
// (J = 6, K = 12 or 11) models the eigenfunctions between the training states
// better than bilinear interpolation, as the paper reports.
TEST(EigenfunctionModelsOffGrid, ContinuousBeatsBilinearAtThePapersRanks) {
  const g::HandModel parallel = g::HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03);
  const g::HandModel three = g::HandModel::threeFinger(0.01, 0.015, 0.02, 0.06, 0.03);
  for (g::TemplateMatrix which : {g::TemplateMatrix::Contact, g::TemplateMatrix::Collision}) {
    const OffGridErrors p = offGridErrors(parallel, 0.4, which, 11);
    EXPECT_LT(p.model_fit, 0.5 * p.model_bilinear);
    EXPECT_LT(p.total_fit, p.total_bilinear);
    const OffGridErrors t = offGridErrors(three, 0.5, which, 12);
    EXPECT_LT(t.model_fit, t.model_bilinear);
    EXPECT_LT(t.total_fit, t.total_bilinear);
  }
}

// At the default ratio (0.7: 41 / 71 components for the parallel hand, 28 / 47
// for the three-finger hand) the higher components vary faster in (d, θ) than
// the 5 mm / 5° grid resolves; there the fit is NOT better than bilinear
// interpolation (see the report), but neither model adds much to the
// truncation error the rank accepts.
TEST(EigenfunctionModelsOffGrid, BothModelsStayCloseToTheSpanAtTheDefaultRatio) {
  for (const g::HandModel& hand : {g::HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03),
                                   g::HandModel::threeFinger(0.01, 0.015, 0.02, 0.06, 0.03)}) {
    for (g::TemplateMatrix which : {g::TemplateMatrix::Contact, g::TemplateMatrix::Collision}) {
      const OffGridErrors e =
          offGridErrors(hand, g::defaultContributionRatio(hand.type()), which, 13);
      EXPECT_LT(e.total_fit, 1.25 * e.truncation);
      EXPECT_LT(e.total_bilinear, 1.25 * e.truncation);
      EXPECT_LT(e.fit_rms, 0.5 * e.model_fit + 1e-3);  // the fit is not merely interpolating
    }
  }
}
