#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace teleop::vision {

/// `dst` = mean of each factor x factor block of `src` (8-bit grey; factor 2 or 4; for 4
/// only the block's middle two rows are read), rounded; the last rows/columns that do not
/// fill a block are dropped. `work` is scratch.
void DecimateMean(const cv::Mat& src, int factor, cv::Mat& dst, std::vector<uint8_t>& work);

/// Max and min of each `tile` x `tile` tile of `src` (8-bit grey; partial tiles count).
/// `work` is scratch.
void TileExtremes(const cv::Mat& src, int tile, cv::Mat& tile_max, cv::Mat& tile_min,
                  std::vector<uint8_t>& work);

/// In place, each pixel of `tile_max` becomes the max (of `tile_min`: the min) over the
/// (2 radius + 1)^2 square around it, clipped to the image: what cv::dilate / cv::erode with a
/// square kernel give, without their per-call set-up, which dominates on a search window's
/// few tiles. O(pixels) when neither side exceeds 2 radius + 1 (a window's grid); larger grids
/// are correct but slower than OpenCV's vector code. `work` is scratch.
void SpreadExtremes(cv::Mat& tile_max, cv::Mat& tile_min, int radius, std::vector<uint8_t>& work);

/// A 4-connected region of a mask.
struct MaskBlob {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;               ///< inclusive bounding box, px of the mask
  int area = 0;                                     ///< pixel count
  int darkest = 255, darkest_x = 0, darkest_y = 0;  ///< lowest value (from `values`) and where
};

/// Work buffers of FindMaskBlobs.
struct MaskBlobWorkspace {
  struct Run {
    int y, x0, x1;  // [x0, x1)
    int parent;
  };
  std::vector<Run> runs;
  std::vector<int> row_first;
  std::vector<MaskBlob> all;
  std::vector<uint8_t> keep;
};

/// The 4-connected regions of `mask` != 0 (8-bit) that do not touch the border and
/// fit in a max_side x max_side box, with the darkest pixel of `values` (same size) in
/// each. Run-length labelling: cost grows with the number of runs, not of pixels.
void FindMaskBlobs(const cv::Mat& mask, const cv::Mat& values, int max_side,
                   MaskBlobWorkspace& work, std::vector<MaskBlob>& blobs);

}  // namespace teleop::vision
