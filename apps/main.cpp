// The `graspability` command-line tool: subcommands detect, synth, bank, bench and eval.
//
// Exit codes: 0 success, 1 runtime error ("graspability: error: ..." on
// stderr), 2 usage error (CLI11 message and a hint to run --help).

#include "commands.h"

#include <graspability/version.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define GRASPABILITY_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define GRASPABILITY_SANITIZED 1
#endif
#endif
#ifndef GRASPABILITY_SANITIZED
#define GRASPABILITY_SANITIZED 0
#endif

#if defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#endif

namespace {

/// Exit code after flushing standard output: `code` if every byte reached it,
/// else 1 with a message (a full disk or /dev/full must not exit 0).
int checkedExit(int code) {
  errno = 0;
  std::cout.flush();
  const bool flushed = std::fflush(stdout) == 0;
  if (!flushed || !std::cout || std::ferror(stdout)) {
    const int err = errno;
    std::cerr << "graspability: error: cannot write to standard output"
              << (err != 0 ? std::string(": ") + std::strerror(err) : std::string())
              << " (output lost; check the disk or the pipe it is redirected to)\n";
    return 1;
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
#if defined(__GLIBC__)
  // One detection allocates and frees tens of MB per level batch. glibc's
  // defaults give blocks of 128 kB and more back to the kernel when they are
  // freed (mmap / heap trim), so each batch first-touches its memory again:
  // ~30 000 page faults and 0.1-0.16 s of system time for the default on a
  // PhoXi capture here. Freed memory is kept for reuse (the CLI runs one job
  // and exits; a long-lived process gets there after its first compute(),
  // when glibc's dynamic thresholds rise).
  // Older glibc may refuse thresholds above 32 MiB (2.36 takes it): then no reserve.
  [[maybe_unused]] const bool kept = mallopt(M_MMAP_THRESHOLD, 256 << 20) == 1;
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#if defined(MADV_HUGEPAGE) && !GRASPABILITY_SANITIZED
  // And the heap is backed by transparent huge pages where the kernel allows
  // them on request (/sys/kernel/mm/transparent_hugepage/enabled at madvise
  // or always): one arena for all threads (the search does not allocate in
  // its loops), grown once by kHeapReserve (address space: untouched pages
  // take no memory) and marked MADV_HUGEPAGE, as GLIBC_TUNABLES=
  // glibc.malloc.hugetlb=1 would do for the arenas it covers: about 2 400
  // page faults instead of 18 000 on depth_1 (docs/performance.md).
  // GRASPABILITY_NO_HUGEPAGES (set, not empty nor 0) turns it off; beyond the
  // reserve the heap grows in ordinary pages. Not under the sanitizers (their
  // allocators are not glibc's) nor where the thresholds are refused.
  const char* no_huge = std::getenv("GRASPABILITY_NO_HUGEPAGES");
  if (kept && !(no_huge && *no_huge && std::strcmp(no_huge, "0") != 0)) {
    mallopt(M_ARENA_MAX, 1);
    constexpr std::size_t kHeapReserve = std::size_t{160} << 20;
    void* block = std::malloc(kHeapReserve);
    const std::uintptr_t start = reinterpret_cast<std::uintptr_t>(block);
    std::free(block);
    const std::uintptr_t huge = std::uintptr_t{2} << 20;
    const std::uintptr_t top = reinterpret_cast<std::uintptr_t>(sbrk(0));
    const std::uintptr_t from = (start + huge - 1) & ~(huge - 1);
    // Only when the block came from the brk heap, just below its top (not
    // from a separate mapping): then [from, top) is the heap's free top.
    if (start != 0 && top > from && top - start <= 2 * kHeapReserve)
      madvise(reinterpret_cast<void*>(from), top - from, MADV_HUGEPAGE);
  }
#endif
#endif
  // Under `ulimit -f` an oversized write must fail with EFBIG (the output
  // writers then keep the old file and report it) instead of killing the process.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{
      "Robot grasp detection on organized point clouds, depth images and bin height "
      "maps (Fast Graspability Evaluation with eigen templates)",
      "graspability"};
  app.set_version_flag("--version", std::string("graspability ") + GRASPABILITY_VERSION);
  graspability::cli::GlobalOptions global;
  CLI::Option* quiet = app.add_flag("-q,--quiet", global.quiet, "No progress messages on stderr");
  CLI::Option* verbose = app.add_flag("-v,--verbose", global.verbose, "Stage timings on stderr");
  quiet->excludes(verbose);
  app.require_subcommand(1);
  app.fallthrough();  // global flags may also follow the subcommand

  graspability::cli::addDetectCommand(app, global);
  graspability::cli::addSynthCommand(app, global);
  graspability::cli::addBankCommand(app, global);
  graspability::cli::addBenchCommand(app, global);
  graspability::cli::addEvalCommand(app, global);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help, version or the usage error
    return checkedExit(code == 0 ? 0 : 2);
  } catch (const std::exception& e) {
    std::cerr << "graspability: error: " << e.what() << "\n";
    return 1;
  } catch (...) {
    std::cerr << "graspability: error: unknown exception\n";
    return 1;
  }
  return checkedExit(0);
}
