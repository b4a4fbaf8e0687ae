#pragma once
/// @file search/fft_correlator.h
/// @brief Internal FFT correlation of padded masks with S×S templates (FFTW,
///        single precision, real-to-complex / complex-to-real).
///
/// API in short (namespace graspability::detail):
///
///     FftCorrelator corr(padded_size, S);          // plans once (global mutex around planning)
///     FftCorrelator::Spectrum mask_spec, tmpl_spec; // aligned std::vector<std::complex<float>>
///     corr.transformImage(padded_mask_32f, mask_spec);   // padded_size, CV_32F
///     corr.transformTemplate(template_32f, tmpl_spec);   // S × S, CV_32F
///     cv::Mat out;                                  // validSize(), CV_32F
///     corr.correlate(mask_spec, tmpl_spec, out);    // thread-safe
///
/// correlate() gives out(r, c) = Σ_{i,j} tmpl(i, j) · image(r + i, c + j) for
/// r < padded.rows − S + 1, c < padded.cols − S + 1: with masks padded by
/// R = (S − 1)/2 on every side, out(r, c) is the response of the template
/// centred on map cell (r, c) — exactly ResponseEngine's T and C.
///
/// Template spectra are stored conjugated and pre-scaled by 1/(fftRows·fftCols),
/// so the product image · template is the (normalised) correlation and spectra
/// are linear: Σ_i δ_i · tmpl_spec_i is the spectrum of Σ_i δ_i · tmpl_i. For
/// such sums, build the product yourself (same length spectrumSize()) and call
/// inverseValid(). All methods are const and thread-safe once constructed
/// (execution uses fftwf_execute_dft_* on per-thread scratch).

#include <opencv2/core/mat.hpp>

#include <fftw3.h>

#include <complex>
#include <cstddef>
#include <new>
#include <vector>

namespace graspability::detail {

/// std::allocator replacement returning fftwf_malloc'd (SIMD-aligned) memory.
template <typename T>
struct FftwAllocator {
  using value_type = T;
  FftwAllocator() noexcept = default;
  template <typename U>
  FftwAllocator(const FftwAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    void* p = fftwf_malloc(n * sizeof(T) > 0 ? n * sizeof(T) : 1);
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) noexcept { fftwf_free(p); }
  template <typename U>
  bool operator==(const FftwAllocator<U>&) const noexcept {
    return true;
  }
  template <typename U>
  bool operator!=(const FftwAllocator<U>&) const noexcept {
    return false;
  }
};

/// Smallest n' >= n of the form 2^a 3^b 5^c with a >= 4 (a multiple of 16).
/// n >= 1. FFTW's estimated plans transform such lengths much faster than
/// odd ones or ones with a factor 7: on the PhoXi captures' padded masks
/// (about 340 x 353 cells) 384 x 384 instead of 343 x 360 cuts the FFT
/// engine's search by about 30 % (three-finger hand; docs/performance.md).
int fftFriendlySize(int n);

/// @brief Correlates images of one padded size with S×S templates by FFT.
class FftCorrelator {
 public:
  using Spectrum = std::vector<std::complex<float>, FftwAllocator<std::complex<float>>>;

  /// @param padded_size  size of every image (cols × rows), each side >= template_size_px
  /// @param template_size_px  S, side of the square templates (>= 1)
  /// @param measure  plan with FFTW_MEASURE (slower planning, ~15 % faster transforms) instead of
  ///                 FFTW_ESTIMATE; the chosen algorithm then depends on timings, so float results
  ///                 may differ from run to run (the engines keep the deterministic default)
  /// @throws std::invalid_argument for sizes out of range.
  FftCorrelator(cv::Size padded_size, int template_size_px, bool measure = false);
  ~FftCorrelator();
  FftCorrelator(const FftCorrelator&) = delete;
  FftCorrelator& operator=(const FftCorrelator&) = delete;

  int fftRows() const { return fft_rows_; }
  int fftCols() const { return fft_cols_; }
  cv::Size paddedSize() const { return padded_size_; }
  int templateSize() const { return template_size_; }
  /// (padded.cols − S + 1) × (padded.rows − S + 1).
  cv::Size validSize() const { return valid_size_; }
  /// Number of complex coefficients of a spectrum: fftRows · (fftCols/2 + 1).
  std::size_t spectrumSize() const { return spectrum_size_; }

  /// Spectrum of a padded image (CV_32F, paddedSize()). NaN must not be passed.
  /// @throws std::invalid_argument for a wrong size or type.
  void transformImage(const cv::Mat& padded_image_32f, Spectrum& out) const;
  /// Conjugated, normalised spectrum of an S×S template (CV_32F), so that
  /// inverse(image · template) is the correlation.
  /// @throws std::invalid_argument for a wrong size or type.
  void transformTemplate(const cv::Mat& template_32f, Spectrum& out) const;
  /// out = valid part of IFFT(image · tmpl) (CV_32F, validSize()). Thread-safe.
  /// @throws std::invalid_argument if a spectrum has the wrong length.
  void correlate(const Spectrum& image, const Spectrum& tmpl, cv::Mat& out_valid_32f) const;
  /// out = valid part of IFFT(product). `product` is destroyed (used as FFTW input). Thread-safe.
  /// @throws std::invalid_argument if the spectrum has the wrong length.
  void inverseValid(Spectrum& product, cv::Mat& out_valid_32f) const;

 private:
  cv::Size padded_size_, valid_size_;
  int template_size_ = 0;
  int fft_rows_ = 0, fft_cols_ = 0;
  std::size_t spectrum_size_ = 0;
  fftwf_plan forward_ = nullptr;
  fftwf_plan inverse_ = nullptr;
};

}  // namespace graspability::detail
