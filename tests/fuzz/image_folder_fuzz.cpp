// Fuzzes the image-folder source (vision/image_folder_source.cpp). The input is split at
// "\n==\n" into: [0] frames.jsonl, [1] truth.jsonl, [2] image names (one per line, at most
// 4; default "000000.png"), [3] image bytes (written to left/ and right/ under every name;
// empty: a valid 16x12 PNG), [4] if present, different bytes for right/ of the last name.
// The folder is built in the scratch folder, opened (loop on), and read for up to
// 2 * pairs + 1 frames. Refusals must be std::runtime_error; frames must be 8-bit 1 or 3
// channels of the first pair's size, and a frame index
// that counts up.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <stdexcept>

#include "tests/fuzz/fuzz_support.h"
#include "vision/image_folder_source.h"

namespace {

namespace fs = std::filesystem;

[[noreturn]] void Fail(const std::string& what) {
  fprintf(stderr, "image_folder: %s\n", what.c_str());
  abort();
}

const std::string& SmallPng() {
  static const std::string png = [] {
    std::vector<unsigned char> bytes;
    cv::imencode(".png", cv::Mat(12, 16, CV_8UC1, cv::Scalar(90)), bytes);
    return std::string(bytes.begin(), bytes.end());
  }();
  return png;
}

void WriteFile(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // Decoders may allocate what a header claims: keep it under libFuzzer's RSS limit.
  setenv("OPENCV_IO_MAX_IMAGE_PIXELS", "16777216", 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<std::string> parts = teleop::fuzz::SplitInput(data, size, "\n==\n");
  const fs::path dir = teleop::fuzz::ScratchDir() / "folder";
  fs::remove_all(dir);
  fs::create_directories(dir / "left");
  fs::create_directories(dir / "right");
  if (parts.size() > 0 && !parts[0].empty()) WriteFile(dir / "frames.jsonl", parts[0]);
  if (parts.size() > 1 && !parts[1].empty()) WriteFile(dir / "truth.jsonl", parts[1]);
  std::vector<std::string> names;
  if (parts.size() > 2) {
    for (const std::string& name : teleop::fuzz::SplitInput(
             reinterpret_cast<const uint8_t*>(parts[2].data()), parts[2].size(), "\n")) {
      // Plain file names only: the source lists left/ and right/, it never takes paths.
      if (name.empty() || name.size() > 64 || name.find('/') != std::string::npos ||
          name.find('\0') != std::string::npos || name == "." || name == "..")
        continue;
      if (names.size() < 4) names.push_back(name);
    }
  }
  if (names.empty()) names.push_back("000000.png");
  const std::string& image = parts.size() > 3 && !parts[3].empty() ? parts[3] : SmallPng();
  for (const std::string& name : names) {
    WriteFile(dir / "left" / name, image);
    WriteFile(dir / "right" / name, image);
  }
  if (parts.size() > 4) WriteFile(dir / "right" / names.back(), parts[4]);

  std::optional<teleop::vision::ImageFolderSource> source;
  try {
    source.emplace(dir.string(), true);
  } catch (const std::runtime_error&) {
    return 0;  // refused with a message: fine
  }
  teleop::vision::StereoFrame frame;
  cv::Size first;
  int64_t previous_index = -1;
  for (size_t i = 0; i < 2 * source->size() + 1; ++i) {
    const auto status = source->Next(frame);
    if (status != teleop::vision::FrameStatus::kFrame) continue;
    if (frame.left.empty() || frame.left.size() != frame.right.size() ||
        frame.left.depth() != CV_8U || (frame.left.channels() != 1 && frame.left.channels() != 3)) {
      Fail("a frame that is not two same-size 8-bit images");
    }
    if (first.empty()) first = frame.left.size();
    if (frame.left.size() != first) Fail("frame size changed");
    if (frame.index < previous_index) Fail("frame index went back");
    previous_index = frame.index;
  }
  return 0;
}
