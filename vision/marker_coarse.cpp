#include "vision/marker_coarse.h"

#include <algorithm>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace teleop::vision {
namespace {

// Rounded mean of two rows of bytes, then of byte pairs: out[i] ~ mean of in[2i], in[2i+1]
// over rows a and b (pavgb rounding, at most +1 grey level of bias per level).
void HalveRows(const uint8_t* a, const uint8_t* b, int out_width, uint8_t* out) {
  int x = 0;
#if defined(__SSE2__)
  const __m128i low = _mm_set1_epi16(0x00FF);
  for (; x + 16 <= out_width; x += 16) {
    const __m128i v0 = _mm_avg_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a + 2 * x)),
                                    _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + 2 * x)));
    const __m128i v1 =
        _mm_avg_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a + 2 * x + 16)),
                     _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + 2 * x + 16)));
    const __m128i even = _mm_packus_epi16(_mm_and_si128(v0, low), _mm_and_si128(v1, low));
    const __m128i odd = _mm_packus_epi16(_mm_srli_epi16(v0, 8), _mm_srli_epi16(v1, 8));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + x), _mm_avg_epu8(even, odd));
  }
#endif
  for (; x < out_width; ++x) {
    const int top = (a[2 * x] + b[2 * x] + 1) >> 1, bottom = (a[2 * x + 1] + b[2 * x + 1] + 1) >> 1;
    out[x] = static_cast<uint8_t>((top + bottom + 1) >> 1);
  }
}

}  // namespace

void DecimateMean(const cv::Mat& src, int factor, cv::Mat& dst, std::vector<uint8_t>& work) {
  CV_Assert(src.type() == CV_8UC1 && (factor == 2 || factor == 4));
  const int width = src.cols / factor, height = src.rows / factor;
  dst.create(height, width, CV_8UC1);
  if (factor == 2) {
    for (int y = 0; y < height; ++y)
      HalveRows(src.ptr<uint8_t>(2 * y), src.ptr<uint8_t>(2 * y + 1), width, dst.ptr<uint8_t>(y));
    return;
  }
  // The middle two rows of each block only (4 wide x 2 high): half the memory traffic,
  // which dominates on images fresh from a camera. +32 bytes of slack for full vectors.
  work.resize(2 * static_cast<size_t>(width) + 32);
  for (int y = 0; y < height; ++y) {
    HalveRows(src.ptr<uint8_t>(4 * y + 1), src.ptr<uint8_t>(4 * y + 2), 2 * width, work.data());
    HalveRows(work.data(), work.data(), width, dst.ptr<uint8_t>(y));
  }
}

void TileExtremes(const cv::Mat& src, int tile, cv::Mat& tile_max, cv::Mat& tile_min,
                  std::vector<uint8_t>& work) {
  CV_Assert(src.type() == CV_8UC1 && tile > 0);
  const int tw = (src.cols + tile - 1) / tile, th = (src.rows + tile - 1) / tile;
  tile_max.create(th, tw, CV_8UC1);
  tile_min.create(th, tw, CV_8UC1);
  work.resize(2 * static_cast<size_t>(src.cols));
  uint8_t* const col_max = work.data();
  uint8_t* const col_min = work.data() + src.cols;
  for (int ty = 0; ty < th; ++ty) {
    const int y0 = ty * tile, y1 = std::min(src.rows, y0 + tile);
    std::memcpy(col_max, src.ptr<uint8_t>(y0), src.cols);
    std::memcpy(col_min, src.ptr<uint8_t>(y0), src.cols);
    uint8_t* __restrict hi = col_max;
    uint8_t* __restrict lo = col_min;
    const int width = src.cols;
    for (int y = y0 + 1; y < y1; ++y) {
      const uint8_t* __restrict row = src.ptr<uint8_t>(y);
      for (int x = 0; x < width; ++x) {
        hi[x] = std::max(hi[x], row[x]);
        lo[x] = std::min(lo[x], row[x]);
      }
    }
    uint8_t* out_max = tile_max.ptr<uint8_t>(ty);
    uint8_t* out_min = tile_min.ptr<uint8_t>(ty);
    for (int tx = 0; tx < tw; ++tx) {
      const int x0 = tx * tile, x1 = std::min(src.cols, x0 + tile);
      uint8_t hi = col_max[x0], lo = col_min[x0];
      for (int x = x0 + 1; x < x1; ++x) {
        hi = std::max(hi, col_max[x]);
        lo = std::min(lo, col_min[x]);
      }
      out_max[tx] = hi;
      out_min[tx] = lo;
    }
  }
}

namespace {

// out[i] = max (kMax) or min of in[j] over j in [i - radius, i + radius] and [0, n), for the n
// values in[0], in[step], ..., into out[0], out[out_step], ... (not in place). When
// n <= 2 radius + 1 every range reaches an end of the line: a prefix or a suffix extreme, O(n).
template <bool kMax>
void Slide(const uint8_t* in, int n, ptrdiff_t step, int radius, uint8_t* out, ptrdiff_t out_step,
           uint8_t* prefix, uint8_t* suffix) {
  const auto take = [](uint8_t a, uint8_t b) { return kMax ? std::max(a, b) : std::min(a, b); };
  if (n <= 2 * radius + 1) {
    prefix[0] = in[0];
    for (int i = 1; i < n; ++i) prefix[i] = take(prefix[i - 1], in[i * step]);
    suffix[n - 1] = in[(n - 1) * step];
    for (int i = n - 2; i >= 0; --i) suffix[i] = take(suffix[i + 1], in[i * step]);
    for (int i = 0; i < n; ++i)
      out[i * out_step] = i <= radius ? prefix[std::min(n - 1, i + radius)] : suffix[i - radius];
    return;
  }
  for (int i = 0; i < n; ++i) {
    const int last = std::min(n - 1, i + radius);
    uint8_t v = in[std::max(0, i - radius) * step];
    for (int j = std::max(0, i - radius) + 1; j <= last; ++j) v = take(v, in[j * step]);
    out[i * out_step] = v;
  }
}

// The extreme over the (2 radius + 1)^2 square around each pixel of `m`, clipped, in place:
// along the columns into scratch, then along the rows back into `m`.
template <bool kMax>
void Spread(cv::Mat& m, int radius, std::vector<uint8_t>& work) {
  const int w = m.cols, h = m.rows;
  work.resize(static_cast<size_t>(w) * h + 2 * static_cast<size_t>(std::max(w, h)));
  uint8_t* columns = work.data();
  uint8_t* prefix = columns + static_cast<size_t>(w) * h;
  uint8_t* suffix = prefix + std::max(w, h);
  const auto stride = static_cast<ptrdiff_t>(m.step[0]);
  for (int x = 0; x < w; ++x)
    Slide<kMax>(m.ptr<uint8_t>(0) + x, h, stride, radius, columns + x, w, prefix, suffix);
  for (int y = 0; y < h; ++y) {
    Slide<kMax>(columns + static_cast<size_t>(y) * w, w, 1, radius, m.ptr<uint8_t>(y), 1, prefix,
                suffix);
  }
}

int Root(std::vector<MaskBlobWorkspace::Run>& runs, int i) {
  while (runs[i].parent != i) {
    runs[i].parent = runs[runs[i].parent].parent;
    i = runs[i].parent;
  }
  return i;
}

void Unite(std::vector<MaskBlobWorkspace::Run>& runs, int a, int b) {
  a = Root(runs, a);
  b = Root(runs, b);
  if (a < b) {
    runs[b].parent = a;
  } else if (b < a) {
    runs[a].parent = b;
  }
}

}  // namespace

void SpreadExtremes(cv::Mat& tile_max, cv::Mat& tile_min, int radius, std::vector<uint8_t>& work) {
  CV_Assert(tile_max.type() == CV_8UC1 && tile_min.type() == CV_8UC1 && radius >= 0);
  Spread<true>(tile_max, radius, work);
  Spread<false>(tile_min, radius, work);
}

void FindMaskBlobs(const cv::Mat& mask, const cv::Mat& values, int max_side,
                   MaskBlobWorkspace& work, std::vector<MaskBlob>& blobs) {
  CV_Assert(mask.type() == CV_8UC1 && values.type() == CV_8UC1 && mask.size() == values.size());
  const int w = mask.cols, h = mask.rows;
  auto& runs = work.runs;
  runs.clear();
  work.row_first.assign(h + 1, 0);
  for (int y = 0; y < h; ++y) {
    work.row_first[y] = static_cast<int>(runs.size());
    const uint8_t* row = mask.ptr<uint8_t>(y);
    int x = 0;
    while (x < w) {
      if (x + 8 <= w) {
        uint64_t word;
        std::memcpy(&word, row + x, 8);
        if (word == 0) {
          x += 8;
          continue;
        }
      }
      if (row[x] == 0) {
        ++x;
        continue;
      }
      const int start = x;
      while (x < w && row[x] != 0) ++x;
      const int index = static_cast<int>(runs.size());
      runs.push_back({y, start, x, index});
    }
    if (y == 0) continue;
    // 4-connectivity: runs of the previous row that share a column with [start, end).
    int p = work.row_first[y - 1];
    const int p_end = work.row_first[y];
    for (int i = work.row_first[y]; i < static_cast<int>(runs.size()); ++i) {
      while (p < p_end && runs[p].x1 <= runs[i].x0) ++p;  // ends before start
      for (int q = p; q < p_end && runs[q].x0 < runs[i].x1; ++q) Unite(runs, i, q);
    }
  }
  work.row_first[h] = static_cast<int>(runs.size());

  auto& all = work.all;
  all.assign(runs.size(), MaskBlob{});
  work.keep.assign(runs.size(), 0);
  for (int i = 0; i < static_cast<int>(runs.size()); ++i) {
    const int root = Root(runs, i);
    MaskBlob& b = all[root];
    const auto& r = runs[i];
    if (b.area == 0) {
      b.x0 = r.x0;
      b.x1 = r.x1 - 1;
      b.y0 = b.y1 = r.y;
      work.keep[root] = 1;
    }
    b.area += r.x1 - r.x0;
    b.x0 = std::min(b.x0, r.x0);
    b.x1 = std::max(b.x1, r.x1 - 1);
    b.y1 = std::max(b.y1, r.y);
    if (r.y == 0 || r.y == h - 1 || r.x0 == 0 || r.x1 == w)
      work.keep[root] = 2;  // touches the border
  }
  for (int i = 0; i < static_cast<int>(runs.size()); ++i) {
    if (work.keep[i] != 1) continue;
    const MaskBlob& b = all[i];
    if (b.x1 - b.x0 + 1 > max_side || b.y1 - b.y0 + 1 > max_side) work.keep[i] = 2;
  }
  for (int i = 0; i < static_cast<int>(runs.size()); ++i) {
    const int root = Root(runs, i);
    if (work.keep[root] != 1) continue;
    MaskBlob& b = all[root];
    const uint8_t* row = values.ptr<uint8_t>(runs[i].y);
    for (int x = runs[i].x0; x < runs[i].x1; ++x) {
      if (row[x] < b.darkest) {
        b.darkest = row[x];
        b.darkest_x = x;
        b.darkest_y = runs[i].y;
      }
    }
  }
  for (int i = 0; i < static_cast<int>(runs.size()); ++i) {
    if (work.keep[i] == 1) blobs.push_back(all[i]);
  }
}

}  // namespace teleop::vision
