/// @file method.cpp
/// @brief Method names and the engine factory (method.h).

#include <graspability/method.h>

#include "eigen/eigen_engine.h"
#include "search/exact_engine.h"

#include <graspability/eigen/eigen_bank.h>
#include <graspability/version.h>

#include "eigen/describe.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>
#include <sstream>
#include <stdexcept>
#include <string>

namespace graspability {
namespace {

/// 64-bit FNV-1a of `text`, as 16 hex digits.
std::string fnv1aHex(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

/// Everything a bank depends on, as text: the hand, the resolution, the
/// training grid, the ratio or count, and the bank format.
std::string bankKey(const HandModel& hand, double resolution_m, const EigenBankOptions& o) {
  std::ostringstream s;
  s.precision(17);
  // The library version too: a newer build may build banks differently.
  s << "graspability-bank-v1 " << GRASPABILITY_VERSION << "\n"
    << hand.toYamlString() << "\nresolution_m " << resolution_m << "\nwidth_step_m "
    << o.width_step_m << "\nangle_step_rad " << o.angle_step_rad << "\ncontribution_ratio "
    << o.contribution_ratio << "\neigen_count " << o.eigen_count;
  return s.str();
}

bool sameResolution(double a, double b) {
  return std::abs(a - b) <= 1e-9 * std::max(1.0, b) && std::abs(a - b) <= 1e-6 * b;
}

struct BankCache {
  std::mutex mutex;
  /// Most recent last; a few banks at most (each is tens of MB).
  std::vector<std::pair<std::string, std::shared_ptr<const EigenBank>>> banks;
  BankCacheStats stats;
};

BankCache& bankCache() {
  static BankCache cache;
  return cache;
}

constexpr std::size_t kBanksInMemory = 4;

std::shared_ptr<const EigenBank> cachedBank(const HandModel& hand, double resolution_m,
                                            const EigenEngineOptions& eigen,
                                            const ProgressCallback& progress) {
  EigenBankOptions options = eigen.bank;
  options.resolution_m = resolution_m;
  const std::string key_text = bankKey(hand, resolution_m, options);
  const std::string key = fnv1aHex(key_text);
  BankCache& cache = bankCache();
  {
    std::lock_guard<std::mutex> lock(cache.mutex);
    for (auto it = cache.banks.begin(); it != cache.banks.end(); ++it) {
      if (it->first != key_text) continue;
      auto bank = it->second;
      cache.banks.erase(it);
      cache.banks.emplace_back(key_text, bank);
      ++cache.stats.memory_hits;
      return bank;
    }
  }
  const std::string folder = eigen.cache_dir.empty() ? bankCacheFolder() : eigen.cache_dir;
  const bool on_disk = !folder.empty() && folder != "-";
  const std::string path = on_disk ? folder + "/" + key + ".bank" : std::string();
  std::shared_ptr<const EigenBank> bank;
  bool rejected = false;
  if (on_disk) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec)) {
      try {
        auto loaded = std::make_shared<const EigenBank>(EigenBank::load(path));
        if (loaded->hand() == hand && sameResolution(loaded->resolution_m(), resolution_m)) {
          bank = std::move(loaded);
        } else {
          rejected = true;  // a hash collision or a hand-edited file: rebuild
        }
      } catch (const std::exception&) {
        rejected = true;  // truncated, corrupted (checksum), older format: rebuild
      }
    }
  }
  const bool built = !bank;
  if (built) {
    bank = std::make_shared<const EigenBank>(EigenBank::build(hand, options, progress));
    if (on_disk) {
      try {
        std::filesystem::create_directories(folder);
        // Atomic (a reader never sees half a file) and by rename only: a FIFO or
        // device in the cache's place is replaced, never written into.
        bank->save(path, NonRegularTarget::Replace);
      } catch (const std::exception&) {
        // A read-only or full cache folder costs only the next build.
      }
    }
  }
  std::lock_guard<std::mutex> lock(cache.mutex);
  if (built)
    ++cache.stats.builds;
  else
    ++cache.stats.disk_hits;
  if (rejected) ++cache.stats.rejected_files;
  cache.banks.emplace_back(key_text, bank);
  if (cache.banks.size() > kBanksInMemory) cache.banks.erase(cache.banks.begin());
  return bank;
}

}  // namespace

std::string bankCacheFolder() {
  if (const char* d = std::getenv("GRASPABILITY_CACHE_DIR"); d && *d) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
    return std::string(x) + "/graspability/banks";
  if (const char* h = std::getenv("HOME"); h && *h)
    return std::string(h) + "/.cache/graspability/banks";
  return "";
}

BankCacheStats bankCacheStats() {
  std::lock_guard<std::mutex> lock(bankCache().mutex);
  return bankCache().stats;
}

void clearBankCache() {
  std::lock_guard<std::mutex> lock(bankCache().mutex);
  bankCache().banks.clear();
  bankCache().stats = BankCacheStats();
}

std::string toString(Method method) {
  switch (method) {
    case Method::Exact:
      return "exact";
    case Method::ExactFft:
      return "exact-fft";
    case Method::EigenGrid:
      return "eigen-grid";
    case Method::EigenLinear:
      return "eigen-linear";
    case Method::EigenFit:
      return "eigen-fit";
  }
  return "unknown";
}

std::vector<std::string> methodNames() {
  std::vector<std::string> out;
  for (Method m : {Method::Exact, Method::ExactFft, Method::EigenGrid, Method::EigenLinear,
                   Method::EigenFit}) {
    out.push_back(toString(m));
  }
  return out;
}

bool isEigenMethod(Method method) { return method != Method::Exact && method != Method::ExactFft; }

Method methodFromString(const std::string& name) {
  for (Method m : {Method::Exact, Method::ExactFft, Method::EigenGrid, Method::EigenLinear,
                   Method::EigenFit}) {
    if (name == toString(m)) return m;
  }
  std::string choices;
  for (const std::string& n : methodNames()) choices += (choices.empty() ? "" : ", ") + n;
  throw std::invalid_argument("graspability: unknown method '" + name + "' (choices: " + choices +
                              ")");
}

std::unique_ptr<ResponseEngine> makeEngine(Method method, const HandModel& hand,
                                           double resolution_m, const EigenEngineOptions& eigen,
                                           const ProgressCallback& progress) {
  EigenfunctionKind kind = EigenfunctionKind::Continuous;
  switch (method) {
    case Method::Exact:
      return supportsBoxEngine(hand) ? makeBoxEngine(hand, resolution_m)
                                     : makeExactEngine(hand, resolution_m);
    case Method::ExactFft:
      return makeExactEngine(hand, resolution_m);
    case Method::EigenGrid:
      kind = EigenfunctionKind::Grid;
      break;
    case Method::EigenLinear:
      kind = EigenfunctionKind::Bilinear;
      break;
    case Method::EigenFit:
      kind = EigenfunctionKind::Continuous;
      break;
  }
  std::shared_ptr<const EigenBank> bank;
  if (eigen.bank_path.empty() && eigen.use_cache) {
    bank = cachedBank(hand, resolution_m, eigen, progress);
  } else if (eigen.bank_path.empty()) {
    EigenBankOptions options = eigen.bank;
    options.resolution_m = resolution_m;
    bank = std::make_shared<const EigenBank>(EigenBank::build(hand, options, progress));
  } else {
    auto loaded = std::make_shared<const EigenBank>(EigenBank::load(eigen.bank_path));
    if (loaded->hand() != hand) {
      throw std::runtime_error("graspability: bank file '" + eigen.bank_path +
                               "' was built for a " + detail::describeHand(loaded->hand()) +
                               ", but the requested hand is a " + detail::describeHand(hand));
    }
    if (!sameResolution(loaded->resolution_m(), resolution_m)) {
      std::ostringstream s;
      s << "graspability: bank file '" << eigen.bank_path << "' was built at a resolution of "
        << loaded->resolution_m() * 1e3 << " mm/cell, but " << resolution_m * 1e3
        << " mm/cell is requested (rebuild it with `graspability bank build --resolution-mm "
        << resolution_m * 1e3 << "`)";
      throw std::runtime_error(s.str());
    }
    bank = std::move(loaded);
  }
  return makeEigenEngine(std::move(bank), kind, eigen.fit_order_j, eigen.fit_order_k);
}

}  // namespace graspability
