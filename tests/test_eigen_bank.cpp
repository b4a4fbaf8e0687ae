// Tests of eigen_bank.h: rank selection, SVD truncation, approximation error
// (eq. 12), training grid and the bank file format.

#include <graspability/eigen/eigen_bank.h>
#include "eigen/eigen_engine.h"
#include <graspability/method.h>
#include <graspability/templates/template_bank.h>

#include <gtest/gtest.h>
#include <unistd.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <limits>
#include <string>
#include <vector>

namespace g = graspability;
namespace fs = std::filesystem;

namespace {

g::HandModel parallelHand() { return g::HandModel::parallel(0.01, 0.02, 0.02, 0.06, 0.03); }
g::HandModel threeFingerHand() { return g::HandModel::threeFinger(0.01, 0.015, 0.02, 0.06, 0.03); }

Eigen::VectorXf spectrum(std::initializer_list<float> values) {
  Eigen::VectorXf v(static_cast<Eigen::Index>(values.size()));
  int i = 0;
  for (float x : values) v[i++] = x;
  return v;
}

/// A 4 mm bank of the parallel hand is small (25 x 25 px, 324 states) and quick to build.
g::EigenBank coarseBank(int eigen_count = 0, double ratio = 0.0) {
  g::EigenBankOptions o;
  o.resolution_m = 0.004;
  o.eigen_count = eigen_count;
  o.contribution_ratio = ratio;
  return g::EigenBank::build(parallelHand(), o);
}

std::string tempPath(const std::string& name) {
  // Per process: test runs of several build trees may share /tmp.
  return (fs::temp_directory_path() / ("graspability_test_eigen_bank_" +
                                       std::to_string(static_cast<long>(::getpid())) + "_" + name))
      .string();
}

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::uint64_t fnv1a64(const char* data, std::size_t n) {
  std::uint64_t h = 14695981039346656037ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

/// Expects load() to throw std::runtime_error whose message names the file and contains `fragment`.
void expectLoadError(const std::string& path, const std::string& fragment) {
  try {
    g::EigenBank::load(path);
    ADD_FAILURE() << "load(" << path << ") did not throw (expected '" << fragment << "')";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(fragment), std::string::npos) << "expected '" << fragment << "' in: " << msg;
  }
}

}  // namespace

TEST(RankForContributionRatio, KnownSpectrum) {
  const Eigen::VectorXf s = spectrum({4, 3, 2, 1});
  EXPECT_EQ(g::rankForContributionRatio(s, 0.4), 1);
  EXPECT_EQ(g::rankForContributionRatio(s, 0.41), 2);
  EXPECT_EQ(g::rankForContributionRatio(s, 0.7), 2);
  EXPECT_EQ(g::rankForContributionRatio(s, 0.9), 3);
  EXPECT_EQ(g::rankForContributionRatio(s, 0.95), 4);
  EXPECT_EQ(g::rankForContributionRatio(s, 1.0), 4);
  EXPECT_EQ(g::rankForContributionRatio(s, 1e-6), 1);
  EXPECT_DOUBLE_EQ(g::contributionRatioOf(s, 0), 0.0);
  EXPECT_DOUBLE_EQ(g::contributionRatioOf(s, 2), 0.7);
  EXPECT_DOUBLE_EQ(g::contributionRatioOf(s, 4), 1.0);
  // Trailing zeros: 100 % is reached before them.
  EXPECT_EQ(g::rankForContributionRatio(spectrum({2, 1, 0, 0}), 1.0), 2);
}

TEST(RankForContributionRatio, RejectsBadInput) {
  const Eigen::VectorXf s = spectrum({4, 3, 2, 1});
  for (double bad : {0.0, -0.1, 1.0 + 1e-9, 1.5, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(g::rankForContributionRatio(s, bad), std::invalid_argument) << bad;
  }
  EXPECT_THROW(g::rankForContributionRatio(Eigen::VectorXf(), 0.5), std::invalid_argument);
  EXPECT_THROW(g::rankForContributionRatio(spectrum({1, -1}), 0.5), std::invalid_argument);
  EXPECT_THROW(g::rankForContributionRatio(spectrum({0, 0}), 0.5), std::invalid_argument);
  EXPECT_THROW(g::rankForContributionRatio(spectrum({1, std::nanf("")}), 0.5),
               std::invalid_argument);
  EXPECT_THROW(g::contributionRatioOf(s, 5), std::invalid_argument);
  EXPECT_THROW(g::contributionRatioOf(s, -1), std::invalid_argument);
  try {
    g::rankForContributionRatio(s, 1.5);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("1.5"), std::string::npos) << e.what();
  }
}

TEST(RmsApproximationErrorCurve, TailOfTheSpectrum) {
  const Eigen::VectorXd c = g::rmsApproximationErrorCurve(spectrum({4, 3, 2, 1}), 2);
  ASSERT_EQ(c.size(), 5);
  EXPECT_NEAR(c[0], std::sqrt(30.0 / 2), 1e-12);
  EXPECT_NEAR(c[1], std::sqrt(14.0 / 2), 1e-12);
  EXPECT_NEAR(c[3], std::sqrt(1.0 / 2), 1e-12);
  EXPECT_EQ(c[4], 0.0);
  EXPECT_THROW(g::rmsApproximationErrorCurve(spectrum({1}), 0), std::invalid_argument);
}

TEST(EigenBank, TrainingGridCoversTheHandRange) {
  const g::EigenBank bank = coarseBank();
  const g::TrainingGrid& grid = bank.grid();
  EXPECT_EQ(grid.n_widths, 9);   // 20..60 mm by 5 mm
  EXPECT_EQ(grid.n_angles, 36);  // 0..175° by 5°
  EXPECT_EQ(grid.states(), 324);
  EXPECT_NEAR(grid.width_min_m, 0.02, 1e-12);
  EXPECT_NEAR(grid.widthMax_m(), 0.06, 1e-12);
  EXPECT_NEAR(grid.period_rad, M_PI, 1e-12);
  EXPECT_NEAR(grid.angle_step_rad * grid.n_angles, M_PI, 1e-12);

  // Steps that do not divide the range or the period are shrunk to ones that do.
  g::EigenBankOptions o;
  o.resolution_m = 0.004;
  o.width_step_m = 0.007;
  o.angle_step_rad = 7.0 * M_PI / 180.0;
  const g::EigenBank odd = g::EigenBank::build(threeFingerHand(), o);
  EXPECT_EQ(odd.grid().n_widths, 7);  // 40 mm in 6 steps of 6.67 mm
  EXPECT_NEAR(odd.grid().width_step_m, 0.04 / 6, 1e-12);
  EXPECT_NEAR(odd.grid().period_rad, 2 * M_PI / 3, 1e-12);
  EXPECT_EQ(odd.grid().n_angles, 18);  // 120° / 7° = 17.1 → 18 steps of 6.67°
  EXPECT_LE(odd.grid().angle_step_rad, o.angle_step_rad);
}

TEST(EigenBank, DecompositionIsOrthonormalAndProjectsTheTemplates) {
  const g::EigenBank bank = coarseBank();
  const g::EigenSet& s = bank.contact();
  const int n = s.count();
  ASSERT_GT(n, 0);
  EXPECT_EQ(s.templates.rows(), bank.size_px() * bank.size_px());
  EXPECT_EQ(s.delta.rows(), n);
  EXPECT_EQ(s.delta.cols(), 324);
  EXPECT_EQ(s.singular_values.size(), 324);  // min(625 px, 324 states)
  EXPECT_EQ(n, g::rankForContributionRatio(s.singular_values, bank.contributionRatio()));
  EXPECT_DOUBLE_EQ(bank.contributionRatio(), g::defaultContributionRatio(g::HandType::Parallel));
  for (int i = 1; i < s.singular_values.size(); ++i)
    EXPECT_GE(s.singular_values[i - 1], s.singular_values[i]);
  const Eigen::MatrixXf gram = s.templates.transpose() * s.templates;
  EXPECT_LT((gram - Eigen::MatrixXf::Identity(n, n)).cwiseAbs().maxCoeff(), 1e-4f);
  // Deterministic signs: every eigen template sums to >= 0 up to rounding.
  for (int i = 0; i < n; ++i)
    EXPECT_GE(s.templates.col(i).sum(), -1e-3f * s.templates.col(i).lpNorm<1>())
        << "component " << i;

  // δ(state) = Uᵀ H(state) for templates rendered directly.
  const g::TemplateBank templates(bank.hand(), bank.resolution_m());
  for (int state : {0, 37, 200, 323}) {
    const int a = state / bank.grid().n_angles, b = state % bank.grid().n_angles;
    const g::TemplatePair p = templates.render({bank.grid().width_m(a), bank.grid().angle_rad(b)});
    const Eigen::Map<const Eigen::VectorXf> h(p.contact.ptr<float>(),
                                              p.contact.rows * p.contact.cols);
    const Eigen::VectorXf expected = s.templates.transpose() * h;
    EXPECT_LT((expected - s.delta.col(state)).cwiseAbs().maxCoeff(), 1e-3f) << "state " << state;
  }
}

TEST(EigenBank, ApproximationErrorFallsWithRankAndFullRankIsExact) {
  const g::EigenBank bank = coarseBank(324);  // every component of both matrices
  for (g::TemplateMatrix which : {g::TemplateMatrix::Contact, g::TemplateMatrix::Collision}) {
    const g::EigenSet& s = bank.set(which);
    ASSERT_EQ(s.count(), 324);
    const Eigen::VectorXd curve = g::rmsApproximationErrorCurve(s.singular_values, 324);
    Eigen::VectorXd previous = bank.approximationErrors(which, 0);
    for (int n : {1, 2, 4, 8, 16, 32, 64, 128, 324}) {
      const Eigen::VectorXd e = bank.approximationErrors(which, n);
      // Projections on nested subspaces: no template's error grows.
      EXPECT_TRUE((e.array() <= previous.array() + 1e-4).all()) << "n = " << n;
      // Eckart–Young: the RMS of eq. 12 over the training set is the spectrum's tail.
      const double rms = std::sqrt(e.squaredNorm() / e.size());
      EXPECT_NEAR(rms, curve[n], 1e-3 + 1e-3 * curve[n]) << "n = " << n;
      previous = e;
    }
    EXPECT_LT(previous.maxCoeff(), 1e-4) << "full rank must reproduce the templates";
  }
  EXPECT_THROW(bank.approximationErrors(g::TemplateMatrix::Contact, 325), std::invalid_argument);
}

TEST(EigenBank, ExplicitCountOverridesTheRatio) {
  const g::EigenBank bank = coarseBank(7, 0.9);
  EXPECT_EQ(bank.contact().count(), 7);
  EXPECT_EQ(bank.collision().count(), 7);
  EXPECT_EQ(bank.requestedEigenCount(), 7);
  EXPECT_EQ(bank.contributionRatio(), 0.0);
  const g::EigenBank by_ratio = coarseBank(0, 0.8);
  EXPECT_EQ(by_ratio.contact().count(),
            g::rankForContributionRatio(by_ratio.contact().singular_values, 0.8));
  EXPECT_EQ(by_ratio.collision().count(),
            g::rankForContributionRatio(by_ratio.collision().singular_values, 0.8));
  EXPECT_GT(by_ratio.contact().count(), coarseBank(0, 0.5).contact().count());
}

TEST(EigenBank, DefaultHandsAtTwoMillimetres) {
  // The numbers of the report; the paper's 5 mm / 5° grid (324 and 216 states).
  for (const g::HandModel& hand : {parallelHand(), threeFingerHand()}) {
    g::EigenBankOptions o;
    const g::EigenBank bank = g::EigenBank::build(hand, o);
    const double ratio = g::defaultContributionRatio(hand.type());
    EXPECT_EQ(bank.contact().count(),
              g::rankForContributionRatio(bank.contact().singular_values, ratio));
    EXPECT_EQ(bank.collision().count(),
              g::rankForContributionRatio(bank.collision().singular_values, ratio));
    EXPECT_EQ(bank.grid().states(), hand.type() == g::HandType::Parallel ? 324 : 216);
    const Eigen::VectorXd et = bank.approximationErrors(g::TemplateMatrix::Contact);
    const Eigen::VectorXd ec = bank.approximationErrors(g::TemplateMatrix::Collision);
    std::printf(
        "[ report ] %s hand, 2 mm cells, %d px templates, %d states, ratio %.2f: "
        "%d contact / %d collision components; eq. 12 error mean/max contact %.2f/%.2f, "
        "collision %.2f/%.2f cells\n",
        hand.typeName().c_str(), bank.size_px(), bank.grid().states(), ratio,
        bank.contact().count(), bank.collision().count(), et.mean(), et.maxCoeff(), ec.mean(),
        ec.maxCoeff());
    EXPECT_LT(et.mean(), bank.approximationErrors(g::TemplateMatrix::Contact, 0).mean());
    EXPECT_LT(ec.mean(), bank.approximationErrors(g::TemplateMatrix::Collision, 0).mean());
  }
}

TEST(EigenBank, RejectsBadOptions) {
  const g::HandModel hand = parallelHand();
  auto expectBad = [&](g::EigenBankOptions o, const std::string& field) {
    try {
      g::EigenBank::build(hand, o);
      ADD_FAILURE() << "no exception for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  g::EigenBankOptions o;
  o.resolution_m = 0;
  expectBad(o, "resolution_m");
  o = {};
  o.resolution_m = std::numeric_limits<double>::quiet_NaN();
  expectBad(o, "resolution_m");
  o = {};
  o.width_step_m = 0;
  expectBad(o, "width_step_m");
  o = {};
  o.angle_step_rad = -1;
  expectBad(o, "angle_step_rad");
  o = {};
  o.contribution_ratio = 1.5;
  expectBad(o, "contribution_ratio");
  o = {};
  o.contribution_ratio = -0.1;
  expectBad(o, "contribution_ratio");
  o = {};
  o.eigen_count = -1;
  expectBad(o, "eigen_count");
  o = {};
  o.resolution_m = 0.004;
  o.eigen_count = 325;  // min(625 px, 324 states) = 324
  expectBad(o, "eigen_count");
  o = {};
  o.resolution_m = 0.0001;  // 825 x 825 px templates x 324 states > 1e8 entries
  expectBad(o, "training matrix");
}

TEST(EigenBankFile, RoundTripsExactly) {
  const g::EigenBank bank = coarseBank(0, 0.6);
  const std::string path = tempPath("roundtrip.bank");
  bank.save(path);
  const g::EigenBank loaded = g::EigenBank::load(path);
  EXPECT_EQ(loaded.hand(), bank.hand());
  EXPECT_EQ(loaded.resolution_m(), bank.resolution_m());
  EXPECT_EQ(loaded.radius_px(), bank.radius_px());
  EXPECT_EQ(loaded.grid(), bank.grid());
  EXPECT_EQ(loaded.contributionRatio(), bank.contributionRatio());
  EXPECT_EQ(loaded.requestedEigenCount(), bank.requestedEigenCount());
  for (g::TemplateMatrix which : {g::TemplateMatrix::Contact, g::TemplateMatrix::Collision}) {
    EXPECT_EQ(loaded.set(which).templates, bank.set(which).templates);
    EXPECT_EQ(loaded.set(which).delta, bank.set(which).delta);
    EXPECT_EQ(loaded.set(which).singular_values, bank.set(which).singular_values);
  }
  // Saving the loaded bank gives the same bytes.
  const std::string again = tempPath("roundtrip2.bank");
  loaded.save(again);
  EXPECT_EQ(readBytes(path), readBytes(again));
  fs::remove(path);
  fs::remove(again);
}

TEST(EigenBankFile, RejectsMissingForeignTruncatedAndCorruptedFiles) {
  const g::EigenBank bank = coarseBank(5);
  const std::string good = tempPath("good.bank");
  bank.save(good);
  const std::string bytes = readBytes(good);
  ASSERT_GT(bytes.size(), 100u);
  const std::string bad = tempPath("bad.bank");

  expectLoadError(tempPath("does_not_exist.bank"), "does not exist");

  writeBytes(bad, "");
  expectLoadError(bad, "truncated");
  writeBytes(bad, "hello, this is not a bank file at all, but it is long enough to have a header");
  expectLoadError(bad, "bad magic");
  writeBytes(bad, "GRSP");
  expectLoadError(bad, "truncated");

  for (std::size_t cut : {std::size_t{12}, std::size_t{23}, std::size_t{24}, std::size_t{100},
                          bytes.size() / 2, bytes.size() - 9, bytes.size() - 1}) {
    writeBytes(bad, bytes.substr(0, cut));
    expectLoadError(bad, "truncated");
  }

  writeBytes(bad, bytes + "xyz");
  expectLoadError(bad, "trailing");

  std::string version = bytes;
  version[8] = 7;
  writeBytes(bad, version);
  expectLoadError(bad, "unsupported format version 7");

  // A flipped byte anywhere in the payload or checksum is caught by the checksum.
  for (std::size_t at : {std::size_t{30}, bytes.size() / 3, bytes.size() - 20, bytes.size() - 3}) {
    std::string flipped = bytes;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x40);
    writeBytes(bad, flipped);
    expectLoadError(bad, "checksum");
  }

  // A huge announced payload length must not be allocated: reported as truncated.
  std::string huge = bytes;
  const std::uint64_t length = std::uint64_t{1} << 60;
  std::memcpy(&huge[16], &length, 8);
  writeBytes(bad, huge);
  expectLoadError(bad, "truncated");

  fs::remove(good);
  fs::remove(bad);
}

TEST(EigenBankFile, RejectsInconsistentContentWithAValidChecksum) {
  const g::EigenBank bank = coarseBank(5);
  const std::string good = tempPath("consistent.bank");
  bank.save(good);
  const std::string bytes = readBytes(good);
  const std::string bad = tempPath("inconsistent.bank");
  // Re-seals a modified payload with a correct checksum.
  auto reseal = [&](std::string b) {
    std::uint64_t length = 0;
    std::memcpy(&length, &b[16], 8);
    const std::uint64_t sum = fnv1a64(b.data() + 24, static_cast<std::size_t>(length));
    std::memcpy(&b[24 + length], &sum, 8);
    writeBytes(bad, b);
  };
  std::uint64_t yaml_length = 0;
  std::memcpy(&yaml_length, &bytes[24], 8);
  const std::size_t after_yaml = 24 + 8 + static_cast<std::size_t>(yaml_length);

  {  // radius that does not match the hand at this resolution
    std::string b = bytes;
    std::int32_t radius = 0;
    std::memcpy(&radius, &b[after_yaml + 8], 4);
    radius += 1;
    std::memcpy(&b[after_yaml + 8], &radius, 4);
    reseal(b);
    expectLoadError(bad, "template radius");
  }
  {  // hand text that is not a hand
    std::string b = bytes;
    b[24 + 8] = '{';
    reseal(b);
    expectLoadError(bad, "hand");
  }
  {  // a count that claims more components than stored: caught before allocation
    std::string b = bytes;
    // grid (8+8+4+8+4+8) + ratio 8 + count 4 after resolution 8 and radius 4
    const std::size_t set_header = after_yaml + 8 + 4 + 40 + 8 + 4;
    std::int32_t count = 0;
    std::memcpy(&count, &b[set_header + 4], 4);
    ASSERT_EQ(count, 5);
    count = 300;
    std::memcpy(&b[set_header + 4], &count, 4);
    reseal(b);
    expectLoadError(bad, "remain");
  }
  fs::remove(good);
  fs::remove(bad);
}

TEST(EigenBankFile, SaveToAnUnwritablePathThrows) {
  const g::EigenBank bank = coarseBank(3);
  EXPECT_THROW(bank.save("/nonexistent_dir_graspability/x.bank"), std::runtime_error);
}

// `graspability bank build|info|plot` (skipped when the CLI is not built).
TEST(BankCommand, BuildInfoPlotAndErrors) {
  const char* cli = std::getenv("GRASPABILITY_CLI");
  if (!cli || !fs::exists(cli)) GTEST_SKIP() << "GRASPABILITY_CLI not set (CLI not built)";
  const std::string hand = std::string(GRASPABILITY_SOURCE_DIR) + "/hands/three_finger.yaml";
  const std::string bank = tempPath("cli.bank");
  const std::string out = tempPath("cli_out.txt"), err = tempPath("cli_err.txt");
  const std::string plots = tempPath("cli_plots");
  auto run = [&](const std::string& args) {
    const std::string command = std::string(cli) + " " + args + " >" + out + " 2>" + err;
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  ASSERT_EQ(run("bank build --hand " + hand + " --resolution-mm 4 --eigen-count 9 --out " + bank),
            0)
      << readBytes(err);
  const g::EigenBank loaded = g::EigenBank::load(bank);
  EXPECT_EQ(loaded.hand(), g::HandModel::fromFile(hand));
  EXPECT_EQ(loaded.contact().count(), 9);
  EXPECT_DOUBLE_EQ(loaded.resolution_m(), 0.004);

  ASSERT_EQ(run("bank info " + bank), 0) << readBytes(err);
  const std::string info = readBytes(out);
  EXPECT_NE(info.find("three_finger"), std::string::npos) << info;
  EXPECT_NE(info.find("contact: 9 eigen templates"), std::string::npos) << info;
  EXPECT_NE(info.find("216 states"), std::string::npos) << info;
  EXPECT_NE(info.find("approximation error"), std::string::npos) << info;
  EXPECT_NE(info.find("continuous (J = 6, K = 11)"), std::string::npos) << info;

  ASSERT_EQ(run("bank plot " + bank + " --out " + plots + " --count 8"), 0) << readBytes(err);
  for (const char* name : {"eigen_templates_contact.png", "eigen_templates_collision.png",
                           "spectrum_contact.png", "spectrum_collision.png"}) {
    EXPECT_GT(fs::file_size(fs::path(plots) / name), 1000u) << name;
  }

  EXPECT_EQ(run("bank info " + bank + ".missing"), 1);
  EXPECT_NE(readBytes(err).find(bank + ".missing"), std::string::npos) << readBytes(err);
  writeBytes(bank, readBytes(bank).substr(0, 100));
  EXPECT_EQ(run("bank info " + bank), 1);
  EXPECT_NE(readBytes(err).find("truncated"), std::string::npos) << readBytes(err);
  EXPECT_EQ(
      run("bank build --hand " + hand + " --contribution-ratio 0.5 --eigen-count 3 --out " + bank),
      2);
  EXPECT_EQ(run("bank build --hand " + hand + ".missing --out " + bank), 1);
  EXPECT_EQ(run("bank build --hand " + hand), 2);  // --out is required
  fs::remove(bank);
  fs::remove(out);
  fs::remove(err);
  fs::remove_all(plots);
}

// A FIFO (or any non-regular file) where the cache keeps a bank is neither
// read nor written into: the bank is built and the FIFO replaced by the bank
// file, so a detection never blocks on it.
TEST(BankCache, AFifoInTheCacheIsReplacedNotWrittenInto) {
  const fs::path dir =
      fs::temp_directory_path() / ("graspability_bank_fifo_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const g::HandModel hand = g::HandModel::parallel(0.010, 0.020, 0.020, 0.060, 0.030);
  g::EigenEngineOptions options;
  options.cache_dir = dir.string();
  options.bank.width_step_m = 0.010;
  options.bank.angle_step_rad = 15.0 * M_PI / 180.0;
  const double res = 0.004;
  g::clearBankCache();
  (void)g::makeEngine(g::Method::EigenFit, hand, res, options);  // learns the cache file's name
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) files.push_back(entry.path());
  ASSERT_EQ(files.size(), 1u);
  fs::remove(files[0]);
  ASSERT_EQ(::mkfifo(files[0].c_str(), 0600), 0);
  g::clearBankCache();
  // Written into, the FIFO blocks the writer until a reader opens it: run the
  // build on a thread, and after a minute fail and read the FIFO to free it.
  auto built = std::async(std::launch::async,
                          [&] { return g::makeEngine(g::Method::EigenFit, hand, res, options); });
  if (built.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
    ADD_FAILURE() << "the bank cache writes into the FIFO " << files[0];
    const int fd = ::open(files[0].c_str(), O_RDONLY);
    char buf[4096];
    while (fd >= 0 && ::read(fd, buf, sizeof buf) > 0) {
    }
    if (fd >= 0) ::close(fd);
  }
  EXPECT_TRUE(built.get());
  EXPECT_EQ(g::bankCacheStats().builds, 1);
  EXPECT_TRUE(fs::is_regular_file(files[0]));
  EXPECT_NO_THROW(g::EigenBank::load(files[0].string()));
  fs::remove_all(dir);
}

// The bank cache of makeEngine(): built once, then reused from memory, then
// (after the memory is cleared, as in a new process) loaded from its file
// with the same matrices; a corrupted file is rebuilt and replaced, and
// use_cache = false always builds.
TEST(BankCache, BuiltOnceThenMemoryThenDiskAndACorruptFileIsRebuilt) {
  const fs::path dir =
      fs::temp_directory_path() / ("graspability_bank_cache_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const g::HandModel hand = g::HandModel::parallel(0.010, 0.020, 0.020, 0.060, 0.030);
  g::EigenEngineOptions options;
  options.cache_dir = dir.string();
  options.bank.width_step_m = 0.010;
  options.bank.angle_step_rad = 15.0 * M_PI / 180.0;
  const double res = 0.004;
  g::clearBankCache();
  auto e1 = g::makeEngine(g::Method::EigenFit, hand, res, options);
  EXPECT_EQ(g::bankCacheStats().builds, 1);
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) files.push_back(entry.path());
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0].extension(), ".bank");

  auto e2 = g::makeEngine(g::Method::EigenLinear, hand, res, options);  // same bank, other model
  EXPECT_EQ(g::bankCacheStats().memory_hits, 1);
  EXPECT_EQ(g::bankCacheStats().builds, 1);

  g::clearBankCache();
  auto e3 = g::makeEngine(g::Method::EigenFit, hand, res, options);
  EXPECT_EQ(g::bankCacheStats().disk_hits, 1);
  EXPECT_EQ(g::bankCacheStats().builds, 0);
  g::EigenBankOptions built_options = options.bank;
  built_options.resolution_m = res;
  const g::EigenBank built = g::EigenBank::build(hand, built_options);
  const g::EigenBank loaded = g::EigenBank::load(files[0].string());
  EXPECT_TRUE(loaded.contact().templates == built.contact().templates);
  EXPECT_TRUE(loaded.collision().delta == built.collision().delta);

  // Another resolution is another bank.
  auto e4 = g::makeEngine(g::Method::EigenFit, hand, 0.005, options);
  EXPECT_EQ(g::bankCacheStats().builds, 1);

  // A flipped byte fails the checksum: rebuilt and replaced, not an error.
  {
    std::fstream f(files[0], std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(files[0]) / 2));
    f.put('\x5a');
  }
  EXPECT_THROW(g::EigenBank::load(files[0].string()), std::runtime_error);
  g::clearBankCache();
  auto e5 = g::makeEngine(g::Method::EigenFit, hand, res, options);
  EXPECT_EQ(g::bankCacheStats().rejected_files, 1);
  EXPECT_EQ(g::bankCacheStats().builds, 1);
  EXPECT_NO_THROW(g::EigenBank::load(files[0].string()));

  options.use_cache = false;
  g::clearBankCache();
  auto e6 = g::makeEngine(g::Method::EigenFit, hand, res, options);
  EXPECT_EQ(g::bankCacheStats().builds + g::bankCacheStats().memory_hits, 0);
  fs::remove_all(dir);
}
