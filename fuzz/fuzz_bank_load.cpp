// libFuzzer target: the bank-file loader, EigenBank::load().
// Contract (eigen_bank.h): any file either loads as a consistent bank or
// throws std::runtime_error naming the file.
//
// Bank files end in an FNV-1a checksum of their payload, which random
// mutations almost never get right, so an input is used in one of two ways:
//  - it starts with the magic "GRSPBANK": written as it is (header, length
//    and checksum checks);
//  - otherwise it is a payload: wrapped in a valid header (format version 1,
//    byte-order mark, length) and checksum, so the fuzzer reaches the parser
//    of the hand, the grid and the matrices. The layout is the one documented
//    in src/eigen/eigen_bank.cpp; a change of format must be mirrored here.
// A loaded bank must be consistent: shapes that match its grid and hand, and
// finite values only (NaN must never reach a convolution).
#include <graspability/eigen/eigen_bank.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "fuzz_util.h"

namespace {

std::uint64_t fnv1a64(const std::uint8_t* data, std::size_t n) {
  std::uint64_t h = 14695981039346656037ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= data[i];
    h *= 1099511628211ull;
  }
  return h;
}

void checkSet(const graspability::EigenSet& s, int pixels, int states, const char* name) {
  namespace fz = graspability::fuzz;
  (void)name;
  if (s.templates.rows() != pixels) fz::violated("eigen templates: rows differ from size_px()²");
  if (s.count() < 1) fz::violated("a loaded set has no eigen template");
  if (s.delta.rows() != s.count() || s.delta.cols() != states)
    fz::violated("eigenfunctions: shape differs from count × grid states");
  if (!s.templates.allFinite() || !s.delta.allFinite() || !s.singular_values.allFinite())
    fz::violated("a loaded bank holds non-finite values (NaN or Inf)");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace gr = graspability;
  static const std::string path = gr::fuzz::tempPath("bank", ".bank");
  static const char kMagic[8] = {'G', 'R', 'S', 'P', 'B', 'A', 'N', 'K'};
  if (size >= 8 && std::memcmp(data, kMagic, 8) == 0) {
    gr::fuzz::writeFile(path, data, size);
  } else {
    std::vector<std::uint8_t> file(24 + size + 8);
    const std::uint32_t version = 1, order = 0x01020304u;
    const std::uint64_t length = size, checksum = fnv1a64(data, size);
    std::memcpy(file.data(), kMagic, 8);
    std::memcpy(file.data() + 8, &version, 4);
    std::memcpy(file.data() + 12, &order, 4);
    std::memcpy(file.data() + 16, &length, 8);
    if (size) std::memcpy(file.data() + 24, data, size);
    std::memcpy(file.data() + 24 + size, &checksum, 8);
    gr::fuzz::writeFile(path, file.data(), file.size());
  }
  try {
    const gr::EigenBank bank = gr::EigenBank::load(path);
    const int pixels = bank.size_px() * bank.size_px();
    const int states = bank.grid().states();
    checkSet(bank.contact(), pixels, states, "contact");
    checkSet(bank.collision(), pixels, states, "collision");
  } catch (const std::runtime_error&) {
    // Documented outcome for a bad bank file.
  }
  return 0;
}
