#pragma once
/// @file detail/simd.h
/// @brief Private: GRASPABILITY_SIMD_CLONES marks a hot loop's function to be
///        compiled twice, for the baseline x86-64 (SSE2) and for AVX2, the
///        copy being chosen at load time by the CPU (GCC's target_clones).
///
/// AVX2 alone brings no fused multiply-add (that is the separate FMA
/// extension), and the library is compiled with -ffp-contract=off
/// (CMakeLists.txt; also what GCC's ISO C++ mode implies), so that no
/// multiply and add are fused even where a build enables FMA: both copies make
/// the same IEEE operations in the same order and give the same floats bit
/// for bit; only the vector width differs.
/// Other compilers and architectures get the one baseline copy. Define
/// GRASPABILITY_NO_SIMD_CLONES to turn it off.

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(GRASPABILITY_NO_SIMD_CLONES)
#define GRASPABILITY_SIMD_CLONES [[gnu::target_clones("avx2", "default")]]
#else
#define GRASPABILITY_SIMD_CLONES
#endif
