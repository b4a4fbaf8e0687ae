// Progress reporting: EigenBank::build (stage "bank"),
// GraspabilityEstimation::setProgressCallback (stage "search"), and the CLI's
// single updating progress line (apps/progress.h), including the real
// `graspability detect` on a pseudo-terminal.
#include <graspability/eigen/eigen_bank.h>
#include <graspability/graspability_estimation.h>
#include <graspability/hand/hand_model.h>
#include <graspability/progress.h>
#include <graspability/synthetic/synthetic.h>

#include <gtest/gtest.h>
#include <pcl/point_types.h>

#include <fcntl.h>
#include <pty.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../apps/progress.h"

extern char** environ;

namespace gr = graspability;

namespace {

constexpr double kDeg = M_PI / 180.0;

struct Call {
  std::string stage;
  std::size_t done, total;
};

/// Checks the contract of progress.h on a recorded sequence of one stage.
void expectWellFormed(const std::vector<Call>& calls, const std::string& stage) {
  ASSERT_FALSE(calls.empty());
  const std::size_t total = calls.front().total;
  EXPECT_GT(total, 0u);
  EXPECT_EQ(calls.front().done, 0u);
  for (std::size_t i = 0; i < calls.size(); ++i) {
    EXPECT_EQ(calls[i].stage, stage) << "call " << i;
    EXPECT_EQ(calls[i].total, total) << "call " << i;
    EXPECT_LE(calls[i].done, total) << "call " << i;
    if (i > 0) {
      EXPECT_GE(calls[i].done, calls[i - 1].done) << "call " << i;
    }
  }
  EXPECT_EQ(calls.back().done, total);
}

gr::EigenBankOptions tinyBankOptions() {
  gr::EigenBankOptions o;
  o.resolution_m = 0.004;
  o.width_step_m = 0.004;
  o.angle_step_rad = 30 * kDeg;
  o.eigen_count = 2;
  return o;
}

gr::HandModel tinyHand() { return gr::HandModel::parallel(0.004, 0.006, 0.004, 0.012, 0.01); }

TEST(BankProgress, OneUnitPerStateThenTwoSvds) {
  std::vector<Call> calls;
  const gr::EigenBank bank = gr::EigenBank::build(
      tinyHand(), tinyBankOptions(), [&](const char* stage, std::size_t done, std::size_t total) {
        calls.push_back({stage, done, total});
      });
  expectWellFormed(calls, "bank");
  const std::size_t f = static_cast<std::size_t>(bank.grid().states());
  ASSERT_GT(f, 1u);
  EXPECT_EQ(calls.front().total, 3 * f);
  // 0, one call per rendered state (1..F), then 2F and 3F after the SVDs.
  ASSERT_EQ(calls.size(), f + 3);
  for (std::size_t s = 1; s <= f; ++s) EXPECT_EQ(calls[s].done, s);
  EXPECT_EQ(calls[f + 1].done, 2 * f);
  EXPECT_EQ(calls[f + 2].done, 3 * f);

  // Reporting does not change the bank.
  const gr::EigenBank plain = gr::EigenBank::build(tinyHand(), tinyBankOptions());
  EXPECT_EQ(plain.contact().singular_values, bank.contact().singular_values);
  EXPECT_EQ(plain.collision().templates, bank.collision().templates);
}

TEST(BankProgress, AThrowingCallbackAbandonsTheBuild) {
  struct Stop {};
  int calls = 0;
  EXPECT_THROW(gr::EigenBank::build(tinyHand(), tinyBankOptions(),
                                    [&](const char*, std::size_t done, std::size_t) {
                                      ++calls;
                                      if (done == 3) throw Stop{};
                                    }),
               Stop);
  EXPECT_EQ(calls, 4);  // 0, 1, 2, 3: nothing after the throw
}

gr::SearchParams coarseSearch() {
  gr::SearchParams p;
  p.width_step_m = 0.01;
  p.angle_step_rad = 30 * kDeg;
  p.level_step_m = 0.005;
  p.max_levels = 4;
  return p;
}

TEST(SearchProgress, ForwardedFromComputeWithoutChangingTheGrasps) {
  const auto cloud = gr::renderScene(gr::makeNamedScene("box", 1), 1);
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setSearchParams(coarseSearch());
  std::vector<gr::Grasp> plain;
  ASSERT_TRUE(est.compute(plain));
  ASSERT_FALSE(plain.empty());

  std::vector<Call> calls;
  est.setProgressCallback([&](const char* stage, std::size_t done, std::size_t total) {
    calls.push_back({stage, done, total});
  });
  std::vector<gr::Grasp> reported;
  ASSERT_TRUE(est.compute(reported));
  expectWellFormed(calls, "search");
  EXPECT_GT(calls.size(), 2u);
  ASSERT_EQ(reported.size(), plain.size());
  for (std::size_t i = 0; i < plain.size(); ++i) {
    EXPECT_EQ(reported[i].score, plain[i].score);
    EXPECT_EQ(reported[i].position_m, plain[i].position_m);
  }

  // Cleared again: no more calls.
  calls.clear();
  est.setProgressCallback({});
  ASSERT_TRUE(est.compute(reported));
  EXPECT_TRUE(calls.empty());
}

// An eigen method without a bank file builds its bank inside compute(): the
// bank's progress comes first, then the search's, each well formed.
TEST(SearchProgress, EigenMethodReportsTheBankBuildThenTheSearch) {
  const auto cloud = gr::renderScene(gr::makeNamedScene("box", 1), 1);
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  gr::SearchParams p = coarseSearch();
  est.setSearchParams(p);
  gr::EigenEngineOptions eigen;
  eigen.bank.eigen_count = 4;
  eigen.use_cache = false;  // a bank from the cache (memory or disk) reports no build
  est.setMethod(gr::Method::EigenFit, eigen);
  std::vector<Call> calls;
  est.setProgressCallback([&](const char* stage, std::size_t done, std::size_t total) {
    calls.push_back({stage, done, total});
  });
  std::vector<gr::Grasp> grasps;
  ASSERT_TRUE(est.compute(grasps));
  std::vector<Call> bank, search;
  for (const Call& c : calls) {
    if (c.stage == "bank") {
      EXPECT_TRUE(search.empty()) << "bank progress after the search started";
      bank.push_back(c);
    } else {
      search.push_back(c);
    }
  }
  expectWellFormed(bank, "bank");
  expectWellFormed(search, "search");
  // The engine (and its bank) is kept: a second compute() reports the search only.
  calls.clear();
  ASSERT_TRUE(est.compute(grasps));
  expectWellFormed(calls, "search");
}

TEST(SearchProgress, AThrowingCallbackMakesComputeFail) {
  const auto cloud = gr::renderScene(gr::makeNamedScene("box", 1), 1);
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setSearchParams(coarseSearch());
  est.setProgressCallback([](const char*, std::size_t done, std::size_t) {
    if (done > 0) throw std::runtime_error("cancelled by the user");
  });
  std::vector<gr::Grasp> grasps;
  testing::internal::CaptureStderr();
  const bool ok = est.compute(grasps);
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_FALSE(ok);
  EXPECT_TRUE(grasps.empty());
  EXPECT_NE(log.find("cancelled by the user"), std::string::npos) << log;
}

// ---------------------------------------------------------------------------
// The CLI's progress line.

using gr::cli::ProgressLine;

struct FakeClock {
  ProgressLine::Clock::time_point t{};
  void advanceMs(int ms) { t += std::chrono::milliseconds(ms); }
};

TEST(ProgressLineTest, DisabledDrawsNothingAndGivesNoCallback) {
  std::ostringstream out;
  {
    ProgressLine line(out, false);
    EXPECT_FALSE(static_cast<bool>(line.callback()));
    line.update("search", 1, 2);
    line.clear();
  }
  EXPECT_EQ(out.str(), "");
}

TEST(ProgressLineTest, ThrottledToTenHertzPaddedAndCleared) {
  std::ostringstream out;
  FakeClock clock;
  {
    ProgressLine line(out, true, [&] { return clock.t; });
    const gr::ProgressCallback cb = line.callback();
    ASSERT_TRUE(static_cast<bool>(cb));
    cb("search", 0, 2700);
    EXPECT_EQ(out.str(), "\rgraspability: search 0% (0/2700)");
    clock.advanceMs(50);
    cb("search", 600, 2700);  // within 100 ms: not drawn
    EXPECT_EQ(out.str(), "\rgraspability: search 0% (0/2700)");
    clock.advanceMs(60);
    out.str("");
    cb("search", 1234, 2700);  // 45.7 % → 45
    EXPECT_EQ(out.str(), "\rgraspability: search 45% (1234/2700)");
    out.str("");
    clock.advanceMs(1);
    cb("bank", 3, 9);  // a new stage is drawn at once, padded over the longer line
    const std::string bank = "graspability: bank 33% (3/9)";
    const std::string previous = "graspability: search 45% (1234/2700)";
    EXPECT_EQ(out.str(), "\r" + bank + std::string(previous.size() - bank.size(), ' '));
    out.str("");
    clock.advanceMs(200);
    cb("bank", 9, 9);
    EXPECT_EQ(out.str(), "\rgraspability: bank 100% (9/9)");
    out.str("");
    line.clear();
    const std::size_t width = std::string("graspability: bank 100% (9/9)").size();
    EXPECT_EQ(out.str(), "\r" + std::string(width, ' ') + "\r");
    out.str("");
    line.clear();  // nothing shown: nothing to erase
    EXPECT_EQ(out.str(), "");
    cb("search", 1, 4);  // shown again after a clear, at once
    EXPECT_EQ(out.str(), "\rgraspability: search 25% (1/4)");
    out.str("");
  }
  // The destructor erases the line that is still shown.
  EXPECT_EQ(out.str(),
            "\r" + std::string(std::string("graspability: search 25% (1/4)").size(), ' ') + "\r");
}

TEST(ProgressLineTest, StderrOnlyWhenATerminalAndNotQuiet) {
  EXPECT_FALSE(ProgressLine::stderrWanted(true));
  EXPECT_EQ(ProgressLine::stderrWanted(false), ::isatty(::fileno(stderr)) == 1);
}

/// True if this machine can open a pseudo-terminal (containers may lack /dev/pts).
bool havePty() {
  int master = -1, slave = -1;
  if (::openpty(&master, &slave, nullptr, nullptr, nullptr) != 0) return false;
  ::close(master);
  ::close(slave);
  return true;
}

// Runs the CLI with `args`, stdout on /dev/null and stderr on the slave side
// of a pseudo-terminal if `tty`, else on a pipe; returns what it wrote to
// stderr ("" and status -1 if it could not be started).
std::string runCli(const std::vector<std::string>& args, bool tty, int& status) {
  status = -1;
  const char* cli = std::getenv("GRASPABILITY_CLI");
  if (cli == nullptr) return "";
  int reader = -1, writer = -1;
  if (tty) {
    if (::openpty(&reader, &writer, nullptr, nullptr, nullptr) != 0) return "";
  } else {
    int fds[2];
    if (::pipe(fds) != 0) return "";
    reader = fds[0];
    writer = fds[1];
  }
  std::vector<std::string> argv_s = {cli};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const int devnull = ::open("/dev/null", O_WRONLY);
  posix_spawn_file_actions_adddup2(&actions, devnull, 1);
  posix_spawn_file_actions_adddup2(&actions, writer, 2);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, cli, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(writer);
  ::close(devnull);
  std::string text;
  if (rc == 0) {
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(reader, buf, sizeof(buf));
      if (n > 0) {
        text.append(buf, static_cast<std::size_t>(n));
      } else if (n < 0 && errno == EINTR) {
        continue;
      } else {
        break;  // EOF, or EIO on the master once the child has exited
      }
    }
    ::waitpid(pid, &status, 0);
  }
  ::close(reader);
  return text;
}

TEST(ProgressLineTest, DetectDrawsAndClearsTheLineOnATerminalOnly) {
  if (std::getenv("GRASPABILITY_CLI") == nullptr) GTEST_SKIP() << "GRASPABILITY_CLI not set";
  if (!havePty()) GTEST_SKIP() << "no pseudo-terminal on this machine";
  const std::string cloud = std::string(GRASPABILITY_SOURCE_DIR) + "/clouds/box.pcd";
  const std::vector<std::string> args = {"detect",           cloud, "--width-step-mm", "10",
                                         "--angle-step-deg", "30",  "--max-levels",    "4"};
  int status = -1;
  const std::string on_tty = runCli(args, true, status);
  ASSERT_TRUE(WIFEXITED(status)) << on_tty;
  EXPECT_EQ(WEXITSTATUS(status), 0) << on_tty;
  // The terminal turns "\n" into "\r\n"; the progress line is "\r" + text.
  const std::size_t first = on_tty.find("\rgraspability: search 0% (0/");
  ASSERT_NE(first, std::string::npos) << on_tty;
  const std::size_t found = on_tty.find("found in");
  ASSERT_NE(found, std::string::npos) << on_tty;
  // Erased (spaces, then back to column 0) before the next message.
  const std::size_t erase = on_tty.rfind("   \r", found);
  EXPECT_TRUE(erase != std::string::npos && erase > first) << on_tty;

  const std::string quiet_args_tty = [&] {
    std::vector<std::string> q = args;
    q.push_back("--quiet");
    return runCli(q, true, status);
  }();
  EXPECT_EQ(quiet_args_tty.find("graspability: search"), std::string::npos) << quiet_args_tty;

  const std::string on_pipe = runCli(args, false, status);
  EXPECT_EQ(WEXITSTATUS(status), 0) << on_pipe;
  EXPECT_NE(on_pipe.find("found in"), std::string::npos) << on_pipe;
  EXPECT_EQ(on_pipe.find('\r'), std::string::npos) << on_pipe;
}

TEST(ProgressLineTest, BankBuildDrawsTheLineAndVerboseStageTimes) {
  if (std::getenv("GRASPABILITY_CLI") == nullptr) GTEST_SKIP() << "GRASPABILITY_CLI not set";
  if (!havePty()) GTEST_SKIP() << "no pseudo-terminal on this machine";
  const std::string hand = std::string(GRASPABILITY_SOURCE_DIR) + "/hands/parallel.yaml";
  const std::string out = testing::TempDir() + "progress_" + std::to_string(::getpid()) + ".bank";
  int status = -1;
  const std::string text =
      runCli({"bank", "build", "--hand", hand, "--resolution-mm", "4", "--width-step-mm", "10",
              "--angle-step-deg", "30", "--out", out, "--verbose"},
             true, status);
  std::remove(out.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << text;
  EXPECT_EQ(WEXITSTATUS(status), 0) << text;
  EXPECT_NE(text.find("\rgraspability: bank 0% (0/"), std::string::npos) << text;
  for (const char* stage : {"render_templates: ", "svd_contact: ", "svd_collision: ", "save: "}) {
    EXPECT_NE(text.find(stage), std::string::npos) << stage << " in " << text;
  }
}

}  // namespace
