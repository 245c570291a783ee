#include "resample.h"

#include "spir/util/parallel.h"

#include <tbb/blocked_range.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

namespace spir::detail {

namespace {

constexpr int kBits = 8;
constexpr int kOne = 1 << kBits;

// Where one output column (or row) reads: taps `first` and `first + 1` of the
// source padded with one border pixel at each end (index 0 and n + 1), and
// the weight of the second tap out of kOne.
struct Tap {
  int first;
  int weight;
};

Tap tapAt(int i, int src_size, double start, double step) {
  const double at = start + (i + 0.5) * step;  // source coordinate
  const double floor = std::floor(at);
  int weight = static_cast<int>(std::lround((at - floor) * kOne));
  // Padded index of the tap at or left of `at`: source pixel k is k + 1.
  long first = static_cast<long>(floor) + 1;
  if (weight == kOne) {
    weight = 0;
    ++first;
  }
  if (first < 0) {
    first = 0;  // both taps would be border: all weight on the border tap
    weight = 0;
  } else if (first > src_size) {
    first = src_size;  // all weight on the far border tap
    weight = kOne;
  }
  return {static_cast<int>(first), weight};
}

// Scratch of one thread, kept from frame to frame: after the first frames a
// resample allocates nothing (TBB's workers live as long as the process).
// A piece of rows' buffers, per thread (a piece never waits, so never nests).
struct Scratch {
  std::vector<std::uint8_t> padded;
  std::vector<std::uint8_t> lines[2];
};

// The column table of one call, per thread and per nesting level: while the
// caller waits for the pieces, TBB may run another frame's resample on the
// same thread, which must not overwrite the table the pieces still read.
class ColumnTable {
 public:
  ColumnTable() : level_(depth_++) {
    if (tables_.size() <= level_) tables_.resize(level_ + 1);
  }
  ~ColumnTable() { --depth_; }
  ColumnTable(const ColumnTable&) = delete;
  ColumnTable& operator=(const ColumnTable&) = delete;
  std::vector<Tap>& taps() { return tables_[level_]; }

 private:
  static thread_local std::size_t depth_;
  static thread_local std::vector<std::vector<Tap>> tables_;
  std::size_t level_;
};
thread_local std::size_t ColumnTable::depth_ = 0;
thread_local std::vector<std::vector<Tap>> ColumnTable::tables_;

// Blends two interpolated rows into an output row. Separate, with restrict
// pointers, so that the compiler vectorises it (a uint8_t store may
// otherwise alias the inputs).
void vertical(const std::uint8_t* __restrict top, const std::uint8_t* __restrict bottom, int weight,
              std::size_t n, std::uint8_t* __restrict out) {
  // 16-bit lanes: 255 * 256 + 128 fits.
  const std::uint16_t w1 = static_cast<std::uint16_t>(weight);
  const std::uint16_t w0 = static_cast<std::uint16_t>(kOne - weight);
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = static_cast<std::uint8_t>(
        static_cast<std::uint16_t>(top[i] * w0 + bottom[i] * w1 + (kOne / 2)) >> kBits);
  }
}

// One piece of output rows on one thread: a source row with a border pixel
// at each end, and two horizontally interpolated rows; cached[k] is the
// padded row index (source row + 1) that lines[k] holds, -1 for none.
class RowPiece {
 public:
  RowPiece(const cv::Mat& src, const cv::Vec3b& border, bool replicate,
           const std::vector<Tap>& columns, Scratch& scratch)
      : src_(src),
        border_(border),
        replicate_(replicate),
        columns_(columns),
        w_(src.cols),
        h_(src.rows),
        row_values_(columns.size() * 3),
        padded_(scratch.padded),
        lines_(scratch.lines) {
    padded_.resize(static_cast<std::size_t>(w_ + 2) * 3);
    for (int c = 0; c < 3; ++c) {
      padded_[static_cast<std::size_t>(c)] = border[c];
      padded_[static_cast<std::size_t>(w_ + 1) * 3 + c] = border[c];
    }
    lines_[0].resize(row_values_);
    lines_[1].resize(row_values_);
  }

  // Output rows [begin, end) of `out`, taking rows of the crop `crop_y` by
  // `sy` source rows an output row.
  void rows(int begin, int end, double crop_y, double sy, cv::Mat& out) {
    for (int y = begin; y < end; ++y) {
      const Tap t = tapAt(y, h_, crop_y, sy);
      const std::uint8_t* top = line(t.first, -1);
      const int top_slot = cached_[0] == t.first ? 0 : 1;
      const std::uint8_t* bottom = line(t.first + 1, top_slot);
      vertical(top, bottom, t.weight, row_values_, out.ptr<std::uint8_t>(y));
    }
  }

 private:
  // Interpolates padded row `r` (0 and h + 1 are border) horizontally.
  void horizontal(int r, std::uint8_t* line) {
    const std::uint8_t* p = padded_.data();
    if (replicate_) {
      const int row = std::clamp(r - 1, 0, h_ - 1);
      std::memcpy(&padded_[3], src_.ptr<std::uint8_t>(row), static_cast<std::size_t>(w_) * 3);
      std::memcpy(&padded_[0], &padded_[3], 3);
      std::memcpy(&padded_[static_cast<std::size_t>(w_ + 1) * 3],
                  &padded_[static_cast<std::size_t>(w_) * 3], 3);
    } else if (r == 0 || r == h_ + 1) {
      for (int x = 1; x <= w_; ++x) {
        std::memcpy(&padded_[static_cast<std::size_t>(x) * 3], border_.val, 3);
      }
    } else {
      std::memcpy(&padded_[3], src_.ptr<std::uint8_t>(r - 1), static_cast<std::size_t>(w_) * 3);
    }
    const std::size_t W = columns_.size();
    for (std::size_t x = 0; x < W; ++x) {
      const Tap t = columns_[x];
      const std::uint8_t* a = p + static_cast<std::size_t>(t.first) * 3;
      const int w1 = t.weight;
      const int w0 = kOne - w1;
      std::uint8_t* o = line + x * 3;
      o[0] = static_cast<std::uint8_t>((a[0] * w0 + a[3] * w1 + kOne / 2) >> kBits);
      o[1] = static_cast<std::uint8_t>((a[1] * w0 + a[4] * w1 + kOne / 2) >> kBits);
      o[2] = static_cast<std::uint8_t>((a[2] * w0 + a[5] * w1 + kOne / 2) >> kBits);
    }
  }

  // The cached line for padded row r, interpolating it if needed; `keep` is
  // the slot the caller still needs.
  const std::uint8_t* line(int r, int keep) {
    for (int k = 0; k < 2; ++k) {
      if (cached_[k] == r) return lines_[k].data();
    }
    const int slot = keep == 0 ? 1 : 0;
    horizontal(r, lines_[slot].data());
    cached_[slot] = r;
    return lines_[slot].data();
  }

  const cv::Mat& src_;
  const cv::Vec3b& border_;
  const bool replicate_;
  const std::vector<Tap>& columns_;
  const int w_;
  const int h_;
  const std::size_t row_values_;  // bytes of an output row
  std::vector<std::uint8_t>& padded_;
  std::vector<std::uint8_t> (&lines_)[2];
  int cached_[2] = {-1, -1};
};

}  // namespace

void resampleBilinear(const cv::Mat& src, const PixelRect& crop, const cv::Vec3b& border,
                      cv::Mat& out, bool replicate) {
  const int W = out.cols;
  const int H = out.rows;
  const double sx = crop.width / W;
  const double sy = crop.height / H;
  ColumnTable table;
  std::vector<Tap>& column_taps = table.taps();
  column_taps.resize(static_cast<std::size_t>(W));
  for (int x = 0; x < W; ++x) {
    column_taps[static_cast<std::size_t>(x)] = tapAt(x, src.cols, crop.x, sx);
  }
  const std::vector<Tap>& columns = column_taps;  // what the pieces read
  parallelFor(tbb::blocked_range<int>(0, H, 32), [&](const tbb::blocked_range<int>& range) {
    thread_local Scratch scratch;
    RowPiece(src, border, replicate, columns, scratch)
        .rows(range.begin(), range.end(), crop.y, sy, out);
  });
}

}  // namespace spir::detail
