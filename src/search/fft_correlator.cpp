#include "search/fft_correlator.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>

namespace graspability::detail {
namespace {

/// FFTW's planner (and plan destruction) is not thread-safe; execution is.
std::mutex& plannerMutex() {
  static std::mutex mutex;
  return mutex;
}

/// Per-thread scratch for the transforms (grown on demand, never shrunk).
struct Scratch {
  std::vector<float, FftwAllocator<float>> real;
  FftCorrelator::Spectrum complex;
};

Scratch& threadScratch() {
  thread_local Scratch scratch;
  return scratch;
}

fftwf_complex* asFftw(std::complex<float>* p) { return reinterpret_cast<fftwf_complex*>(p); }

std::string sizeText(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

}  // namespace

int fftFriendlySize(int n) {
  if (n < 1)
    throw std::invalid_argument("fftFriendlySize: n must be >= 1, got " + std::to_string(n));
  for (long long m = (n + 15LL) / 16 * 16;; m += 16) {
    long long k = m;
    for (int p : {2, 3, 5}) {
      while (k % p == 0) k /= p;
    }
    if (k == 1) return static_cast<int>(m);
  }
}

FftCorrelator::FftCorrelator(cv::Size padded_size, int template_size_px, bool measure)
    : padded_size_(padded_size), template_size_(template_size_px) {
  constexpr int kMaxSide = 1 << 15;
  if (template_size_px < 1 || template_size_px > kMaxSide) {
    throw std::invalid_argument("FftCorrelator: template size must be in [1, " +
                                std::to_string(kMaxSide) + "] px, got " +
                                std::to_string(template_size_px));
  }
  if (padded_size.width < template_size_px || padded_size.height < template_size_px ||
      padded_size.width > kMaxSide || padded_size.height > kMaxSide) {
    throw std::invalid_argument("FftCorrelator: padded size " + sizeText(padded_size) +
                                " must be at least the template size " +
                                std::to_string(template_size_px) + " and at most " +
                                std::to_string(kMaxSide) + " on each side");
  }
  valid_size_ =
      cv::Size(padded_size.width - template_size_px + 1, padded_size.height - template_size_px + 1);
  // Circular correlation of size N >= padded size never wraps inside the valid
  // region: r + i <= padded.rows − 1 < N.
  fft_rows_ = fftFriendlySize(padded_size.height);
  fft_cols_ = fftFriendlySize(padded_size.width);
  spectrum_size_ = static_cast<std::size_t>(fft_rows_) * (fft_cols_ / 2 + 1);

  std::vector<float, FftwAllocator<float>> real(static_cast<std::size_t>(fft_rows_) * fft_cols_);
  Spectrum spec(spectrum_size_);
  const unsigned flags = measure ? FFTW_MEASURE : FFTW_ESTIMATE;
  std::lock_guard<std::mutex> lock(plannerMutex());
  forward_ = fftwf_plan_dft_r2c_2d(fft_rows_, fft_cols_, real.data(), asFftw(spec.data()), flags);
  inverse_ = fftwf_plan_dft_c2r_2d(fft_rows_, fft_cols_, asFftw(spec.data()), real.data(),
                                   flags | FFTW_DESTROY_INPUT);
  if (!forward_ || !inverse_) {
    if (forward_) fftwf_destroy_plan(forward_);
    if (inverse_) fftwf_destroy_plan(inverse_);
    throw std::runtime_error("FftCorrelator: FFTW could not plan a " + std::to_string(fft_rows_) +
                             "x" + std::to_string(fft_cols_) + " transform");
  }
}

FftCorrelator::~FftCorrelator() {
  std::lock_guard<std::mutex> lock(plannerMutex());
  fftwf_destroy_plan(forward_);
  fftwf_destroy_plan(inverse_);
}

void FftCorrelator::transformImage(const cv::Mat& padded_image_32f, Spectrum& out) const {
  if (padded_image_32f.type() != CV_32FC1 || padded_image_32f.size() != padded_size_) {
    throw std::invalid_argument("FftCorrelator::transformImage: expected a CV_32F image of " +
                                sizeText(padded_size_) + ", got type " +
                                std::to_string(padded_image_32f.type()) + " of " +
                                sizeText(padded_image_32f.size()));
  }
  Scratch& s = threadScratch();
  s.real.assign(static_cast<std::size_t>(fft_rows_) * fft_cols_, 0.0f);
  for (int r = 0; r < padded_size_.height; ++r) {
    std::memcpy(s.real.data() + static_cast<std::size_t>(r) * fft_cols_,
                padded_image_32f.ptr<float>(r), sizeof(float) * padded_size_.width);
  }
  out.resize(spectrum_size_);
  fftwf_execute_dft_r2c(forward_, s.real.data(), asFftw(out.data()));
}

void FftCorrelator::transformTemplate(const cv::Mat& template_32f, Spectrum& out) const {
  if (template_32f.type() != CV_32FC1 || template_32f.rows != template_size_ ||
      template_32f.cols != template_size_) {
    throw std::invalid_argument(
        "FftCorrelator::transformTemplate: expected a CV_32F template of " +
        std::to_string(template_size_) + "x" + std::to_string(template_size_) + ", got type " +
        std::to_string(template_32f.type()) + " of " + sizeText(template_32f.size()));
  }
  Scratch& s = threadScratch();
  s.real.assign(static_cast<std::size_t>(fft_rows_) * fft_cols_, 0.0f);
  for (int r = 0; r < template_size_; ++r) {
    std::memcpy(s.real.data() + static_cast<std::size_t>(r) * fft_cols_, template_32f.ptr<float>(r),
                sizeof(float) * template_size_);
  }
  out.resize(spectrum_size_);
  fftwf_execute_dft_r2c(forward_, s.real.data(), asFftw(out.data()));
  // conj(FFT(t)) turns the product into a correlation; FFTW's inverse is unnormalised.
  const float scale = 1.0f / (static_cast<float>(fft_rows_) * static_cast<float>(fft_cols_));
  for (auto& v : out) v = std::conj(v) * scale;
}

void FftCorrelator::correlate(const Spectrum& image, const Spectrum& tmpl,
                              cv::Mat& out_valid_32f) const {
  if (image.size() != spectrum_size_ || tmpl.size() != spectrum_size_) {
    throw std::invalid_argument("FftCorrelator::correlate: spectra must have " +
                                std::to_string(spectrum_size_) + " coefficients, got " +
                                std::to_string(image.size()) + " and " +
                                std::to_string(tmpl.size()));
  }
  Scratch& s = threadScratch();
  s.complex.resize(spectrum_size_);
  const std::complex<float>* a = image.data();
  const std::complex<float>* b = tmpl.data();
  std::complex<float>* p = s.complex.data();
  for (std::size_t i = 0; i < spectrum_size_; ++i) {
    // Plain complex product (std::complex operator* checks for NaN/inf, slowly).
    const float re = a[i].real() * b[i].real() - a[i].imag() * b[i].imag();
    const float im = a[i].real() * b[i].imag() + a[i].imag() * b[i].real();
    p[i] = {re, im};
  }
  inverseValid(s.complex, out_valid_32f);
}

void FftCorrelator::inverseValid(Spectrum& product, cv::Mat& out_valid_32f) const {
  if (product.size() != spectrum_size_) {
    throw std::invalid_argument("FftCorrelator::inverseValid: spectrum must have " +
                                std::to_string(spectrum_size_) + " coefficients, got " +
                                std::to_string(product.size()));
  }
  Scratch& s = threadScratch();
  s.real.resize(static_cast<std::size_t>(fft_rows_) * fft_cols_);
  fftwf_execute_dft_c2r(inverse_, asFftw(product.data()), s.real.data());
  out_valid_32f.create(valid_size_, CV_32FC1);
  for (int r = 0; r < valid_size_.height; ++r) {
    std::memcpy(out_valid_32f.ptr<float>(r),
                s.real.data() + static_cast<std::size_t>(r) * fft_cols_,
                sizeof(float) * valid_size_.width);
  }
}

}  // namespace graspability::detail
