// VideoWriter: RGB frames into a video file with Debian's FFmpeg libraries (libavformat, libavcodec,
// libswscale) -- no container or codec code of our own.
//
// The container comes from the file name's extension, as ffmpeg's command line guesses it: .mp4 and .mkv get
// H.264 (libx264, yuv420p, CRF 23) when the library has it, else MPEG-4 part 2; .webm gets VP9; .gif gets the
// GIF encoder on 8-bit RGB with ordered dithering (libswscale). Frames are written to a temporary file beside
// the target and renamed at Close(), so a crash leaves no truncated video under the final name.
//
// Thread safety: one writer per thread.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "common/status.h"

namespace rqf {

// One frame: height rows of width RGB pixels, top row first, 3 bytes per pixel.
struct RgbFrame {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  // width * height * 3
  uint8_t* row(int y) { return rgb.data() + size_t(y) * width * 3; }
  const uint8_t* row(int y) const { return rgb.data() + size_t(y) * width * 3; }
};

struct VideoOptions {
  int width = 640;   // pixels; even for the yuv420p codecs
  int height = 480;
  int fps = 30;      // frames per second of the file
};

class VideoWriter {
 public:
  // kInvalidArgument for an extension no muxer knows, odd sizes for a yuv420p codec, or fps outside 1..240;
  // kFailedPrecondition when the FFmpeg build has no encoder for the container; kIoError when the file cannot be
  // created.
  static StatusOr<std::unique_ptr<VideoWriter>> Open(const std::filesystem::path& path, const VideoOptions& options);
  ~VideoWriter();  // without Close(): the temporary file is removed
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Encodes one frame, scaled to the video's size if it has another.
  Status Add(const RgbFrame& frame);
  // Flushes the encoder, writes the trailer and renames the file into place.
  Status Close();

  const std::string& codec_name() const { return codec_name_; }
  int64_t frames_written() const { return frames_; }

 private:
  struct Impl;
  explicit VideoWriter(std::unique_ptr<Impl> impl);
  Status Drain();  // writes every packet the encoder has ready

  std::unique_ptr<Impl> impl_;
  std::string codec_name_;
  int64_t frames_ = 0;
};

// The frame as one PNG image (libavcodec's PNG encoder), written atomically to `path`.
Status WritePng(const RgbFrame& frame, const std::filesystem::path& path);

}  // namespace rqf
