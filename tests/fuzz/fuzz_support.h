#pragma once
// Shared by the fuzz targets (tests/fuzz/README.md): a scratch folder for the
// targets whose parsers read files, a reader that turns the fuzzer's bytes
// into values, and a failure that libFuzzer reports as a crash.
//
// Each target defines LLVMFuzzerTestOneInput (and may define
// LLVMFuzzerInitialize). Built with clang and -fsanitize=fuzzer it is a
// libFuzzer binary; built otherwise it links replay_main.cpp and runs the
// files it is given once each (the seed corpus, as a CTest test).

#include <spir/engine/jpeg.h>

#include <opencv2/core.hpp>

#include <unistd.h>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace spir::fuzz {

/// A broken property: printed, then abort(), which libFuzzer saves as a crash.
[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "spir fuzz: property broken: %s\n", what.c_str());
  std::abort();
}

/// This process's scratch folder (under TMPDIR, else /tmp), removed at exit
/// unless SPIR_FUZZ_KEEP_SCRATCH is set (to look at a target's template).
inline const std::filesystem::path& scratchDir() {
  struct Dir {
    std::filesystem::path path;
    Dir() {
      const char* base = std::getenv("TMPDIR");
      path = std::filesystem::path(base && *base ? base : "/tmp") /
             ("spir-fuzz-" + std::to_string(::getpid()));
      std::filesystem::remove_all(path);
      std::filesystem::create_directories(path);
    }
    ~Dir() {
      if (std::getenv("SPIR_FUZZ_KEEP_SCRATCH")) return;
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  };
  static const Dir dir;
  return dir.path;
}

inline void writeFile(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  if (!out) fail("cannot write the scratch file " + path.string());
}

inline void writeFile(const std::filesystem::path& path, std::string_view text) {
  writeFile(path, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

/// A 32x24 frame of noise as JPEG (quality 80), encoded once.
inline const std::vector<std::uint8_t>& smallJpeg() {
  static const std::vector<std::uint8_t> jpeg = [] {
    cv::Mat card(24, 32, CV_8UC3);
    cv::randu(card, 0, 255);
    return encodeJpeg(card, 80);
  }();
  return jpeg;
}

/// Reads values off the front of the input; past its end every value is 0.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }

  std::uint8_t byte() {
    if (size_ == 0) return 0;
    --size_;
    return *data_++;
  }

  /// A double: one byte picks a plain value (small, negative, zero, huge,
  /// NaN, infinite) or, for 0xFF, the next eight bytes as they are.
  double number() {
    static constexpr double kPlain[] = {0.0,    1.0,    -1.0, 0.5,   1e-9,  1e6,  1e9,   1e300,
                                        -1e300, 1e-300, 2.5,  -0.25, 100.0, 1e18, 3.0e8, 0.02};
    const std::uint8_t pick = byte();
    if (pick == 0xFF) {
      double value = 0.0;
      const std::size_t n = std::min(size_, sizeof value);
      std::memcpy(&value, data_, n);
      data_ += n;
      size_ -= n;
      return value;
    }
    if (pick == 0xFE) return std::numeric_limits<double>::quiet_NaN();
    if (pick == 0xFD) return std::numeric_limits<double>::infinity();
    if (pick == 0xFC) return -std::numeric_limits<double>::infinity();
    if (pick < 0x80) return kPlain[pick % std::size(kPlain)];
    return (pick - 0xBE) * 0.125;  // -7.75 .. 7.5 in eighths
  }

  /// The rest of the input.
  std::span<const std::uint8_t> rest() {
    std::span<const std::uint8_t> all(data_, size_);
    data_ += size_;
    size_ = 0;
    return all;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
};

inline std::string asText(std::span<const std::uint8_t> bytes) {
  return std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

inline std::string readAll(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// A valid folder of files (a log, a sequence) written once, of which each
/// input replaces one file, put back afterwards: replace(), then restore().
class TemplateFiles {
 public:
  /// `names` relative to `dir`, which must hold them all by now.
  TemplateFiles(std::filesystem::path dir, std::vector<std::string> names)
      : dir_(std::move(dir)), names_(std::move(names)) {
    for (const std::string& name : names_) originals_.push_back(readAll(dir_ / name));
  }
  /// Picks a file by `pick` (modulo their number) and writes `bytes` to it.
  void replace(std::size_t pick, std::span<const std::uint8_t> bytes) {
    replaced_ = pick % names_.size();
    writeFile(dir_ / names_[replaced_], bytes);
  }
  void restore() { writeFile(dir_ / names_[replaced_], originals_[replaced_]); }

 private:
  std::filesystem::path dir_;
  std::vector<std::string> names_;
  std::vector<std::string> originals_;
  std::size_t replaced_ = 0;
};

}  // namespace spir::fuzz
