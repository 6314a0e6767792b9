#include "tools/render/video_writer.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <unistd.h>

#include <fmt/core.h>

#include <system_error>

#include "common/atomic_file.h"

namespace rqf {
namespace {

std::string AvError(int code) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, text, sizeof(text));
  return text;
}

// The encoder for a container: H.264 where the muxer's default is H.264 or MPEG-4 and libx264 is present.
const AVCodec* ChooseEncoder(const AVOutputFormat* format) {
  if (format->video_codec == AV_CODEC_ID_GIF) return avcodec_find_encoder(AV_CODEC_ID_GIF);
  if (format->video_codec == AV_CODEC_ID_VP9 || format->video_codec == AV_CODEC_ID_VP8) {
    if (const AVCodec* vp9 = avcodec_find_encoder(AV_CODEC_ID_VP9)) return vp9;
  }
  if (const AVCodec* h264 = avcodec_find_encoder(AV_CODEC_ID_H264);
      h264 && avformat_query_codec(format, AV_CODEC_ID_H264, FF_COMPLIANCE_NORMAL) == 1) {
    return h264;
  }
  if (avformat_query_codec(format, AV_CODEC_ID_MPEG4, FF_COMPLIANCE_NORMAL) == 1) {
    return avcodec_find_encoder(AV_CODEC_ID_MPEG4);
  }
  return avcodec_find_encoder(format->video_codec);
}

struct CodecContextDeleter {
  void operator()(AVCodecContext* c) const { avcodec_free_context(&c); }
};
struct FrameDeleter {
  void operator()(AVFrame* f) const { av_frame_free(&f); }
};
struct PacketDeleter {
  void operator()(AVPacket* p) const { av_packet_free(&p); }
};
struct SwsDeleter {
  void operator()(SwsContext* s) const { sws_freeContext(s); }
};

// Converts RGB24 frames into `frame`'s pixel format and size.
Status ConvertInto(SwsContext* sws, const RgbFrame& rgb, AVFrame* frame) {
  if (int rc = av_frame_make_writable(frame); rc < 0) return InternalError("av_frame_make_writable: " + AvError(rc));
  const uint8_t* src[1] = {rgb.rgb.data()};
  const int src_stride[1] = {rgb.width * 3};
  sws_scale(sws, src, src_stride, 0, rgb.height, frame->data, frame->linesize);
  return Status::Ok();
}

}  // namespace

struct VideoWriter::Impl {
  std::filesystem::path path, temp_path;
  AVFormatContext* format = nullptr;
  std::unique_ptr<AVCodecContext, CodecContextDeleter> codec;
  std::unique_ptr<AVFrame, FrameDeleter> frame;
  std::unique_ptr<AVPacket, PacketDeleter> packet;
  std::unique_ptr<SwsContext, SwsDeleter> sws;
  AVStream* stream = nullptr;
  int source_width = 0, source_height = 0;  // of the frames sws converts
  bool closed = false;
  VideoOptions options;

  ~Impl() {
    if (format) {
      if (format->pb) avio_closep(&format->pb);
      avformat_free_context(format);
    }
    if (!closed && !temp_path.empty()) {
      std::error_code ec;
      std::filesystem::remove(temp_path, ec);
    }
  }
};

VideoWriter::VideoWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
VideoWriter::~VideoWriter() = default;

StatusOr<std::unique_ptr<VideoWriter>> VideoWriter::Open(const std::filesystem::path& path,
                                                         const VideoOptions& options) {
  if (options.fps < 1 || options.fps > 240) return InvalidArgumentError(fmt::format("fps {}: 1..240", options.fps));
  if (options.width < 16 || options.height < 16) {
    return InvalidArgumentError(fmt::format("a {}x{} video: at least 16x16 pixels", options.width, options.height));
  }
  // libx264 prints its statistics at AV_LOG_INFO; the program reports what it wrote itself.
  av_log_set_level(AV_LOG_ERROR);
  const AVOutputFormat* muxer = av_guess_format(nullptr, path.filename().c_str(), nullptr);
  if (!muxer) {
    return InvalidArgumentError(path.string() + ": no container for the extension '" + path.extension().string() +
                                "' (use .mp4, .mkv, .webm or .gif)");
  }
  const AVCodec* encoder = ChooseEncoder(muxer);
  if (!encoder) {
    return FailedPreconditionError(fmt::format("this FFmpeg build has no video encoder for {} ({})", muxer->name,
                                               path.string()));
  }
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->options = options;
  impl->temp_path = path;
  impl->temp_path.replace_filename(fmt::format(".{}.{}.partial{}", path.stem().string(), ::getpid(),
                                               path.extension().string()));
  if (int rc = avformat_alloc_output_context2(&impl->format, muxer, nullptr, impl->temp_path.c_str()); rc < 0) {
    return InternalError("avformat_alloc_output_context2: " + AvError(rc));
  }
  impl->codec.reset(avcodec_alloc_context3(encoder));
  AVCodecContext* c = impl->codec.get();
  // The first pixel format the encoder lists is its native one (yuv420p for libx264 and VP9, rgb8 for GIF).
  c->pix_fmt = encoder->pix_fmts ? encoder->pix_fmts[0] : AV_PIX_FMT_YUV420P;
  const AVPixFmtDescriptor* pix = av_pix_fmt_desc_get(c->pix_fmt);
  if (pix && (pix->log2_chroma_w || pix->log2_chroma_h) && (options.width % 2 || options.height % 2)) {
    return InvalidArgumentError(fmt::format("{}x{}: {} needs an even width and height", options.width,
                                            options.height, encoder->name));
  }
  c->width = options.width;
  c->height = options.height;
  c->time_base = AVRational{1, options.fps};
  c->framerate = AVRational{options.fps, 1};
  c->gop_size = options.fps * 2;
  if (encoder->id == AV_CODEC_ID_H264) av_opt_set(c->priv_data, "crf", "23", 0);
  if (encoder->id == AV_CODEC_ID_H264) av_opt_set(c->priv_data, "preset", "medium", 0);
  if (encoder->id == AV_CODEC_ID_VP9) av_opt_set(c->priv_data, "crf", "32", 0);
  if (encoder->id == AV_CODEC_ID_MPEG4) c->bit_rate = 2'000'000;
  if (impl->format->oformat->flags & AVFMT_GLOBALHEADER) c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  if (int rc = avcodec_open2(c, encoder, nullptr); rc < 0) {
    return InternalError(fmt::format("opening the {} encoder: {}", encoder->name, AvError(rc)));
  }
  impl->stream = avformat_new_stream(impl->format, nullptr);
  if (!impl->stream) return InternalError("avformat_new_stream failed");
  impl->stream->time_base = c->time_base;
  impl->stream->avg_frame_rate = c->framerate;
  if (int rc = avcodec_parameters_from_context(impl->stream->codecpar, c); rc < 0) {
    return InternalError("avcodec_parameters_from_context: " + AvError(rc));
  }
  if (int rc = avio_open(&impl->format->pb, impl->temp_path.c_str(), AVIO_FLAG_WRITE); rc < 0) {
    return IoError(fmt::format("cannot create {}: {}", impl->temp_path.string(), AvError(rc)));
  }
  if (int rc = avformat_write_header(impl->format, nullptr); rc < 0) {
    return IoError(fmt::format("writing the header of {}: {}", path.string(), AvError(rc)));
  }
  impl->frame.reset(av_frame_alloc());
  impl->frame->format = c->pix_fmt;
  impl->frame->width = c->width;
  impl->frame->height = c->height;
  if (int rc = av_frame_get_buffer(impl->frame.get(), 0); rc < 0) {
    return InternalError("av_frame_get_buffer: " + AvError(rc));
  }
  impl->packet.reset(av_packet_alloc());
  std::unique_ptr<VideoWriter> writer(new VideoWriter(std::move(impl)));
  writer->codec_name_ = encoder->name;
  return writer;
}

Status VideoWriter::Add(const RgbFrame& frame) {
  if (frame.width < 1 || frame.height < 1 || frame.rgb.size() != size_t(frame.width) * frame.height * 3) {
    return InvalidArgumentError(fmt::format("a frame of {} bytes is not {}x{} RGB", frame.rgb.size(), frame.width,
                                            frame.height));
  }
  if (!impl_->sws || frame.width != impl_->source_width || frame.height != impl_->source_height) {
    // Same size: a pure colour conversion (SWS_POINT); smaller: area averaging. For rgb8 (GIF) libswscale
    // dithers.
    const bool same = frame.width == impl_->options.width && frame.height == impl_->options.height;
    impl_->sws.reset(sws_getContext(frame.width, frame.height, AV_PIX_FMT_RGB24, impl_->options.width,
                                    impl_->options.height, impl_->codec->pix_fmt, same ? SWS_POINT : SWS_AREA,
                                    nullptr, nullptr, nullptr));
    if (!impl_->sws) return InternalError("libswscale cannot convert the frames to the encoder's pixel format");
    impl_->source_width = frame.width;
    impl_->source_height = frame.height;
  }
  RQF_RETURN_IF_ERROR(ConvertInto(impl_->sws.get(), frame, impl_->frame.get()));
  impl_->frame->pts = frames_;
  if (int rc = avcodec_send_frame(impl_->codec.get(), impl_->frame.get()); rc < 0) {
    return InternalError("avcodec_send_frame: " + AvError(rc));
  }
  ++frames_;
  return Drain();
}

Status VideoWriter::Drain() {
  AVCodecContext* c = impl_->codec.get();
  for (;;) {
    const int rc = avcodec_receive_packet(c, impl_->packet.get());
    if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return Status::Ok();
    if (rc < 0) return InternalError("avcodec_receive_packet: " + AvError(rc));
    av_packet_rescale_ts(impl_->packet.get(), c->time_base, impl_->stream->time_base);
    impl_->packet->stream_index = impl_->stream->index;
    const int written = av_interleaved_write_frame(impl_->format, impl_->packet.get());
    if (written < 0) return IoError(fmt::format("writing {}: {}", impl_->path.string(), AvError(written)));
  }
}

Status VideoWriter::Close() {
  if (impl_->closed) return Status::Ok();
  if (int rc = avcodec_send_frame(impl_->codec.get(), nullptr); rc < 0 && rc != AVERROR_EOF) {
    return InternalError("flushing the encoder: " + AvError(rc));
  }
  RQF_RETURN_IF_ERROR(Drain());
  if (int rc = av_write_trailer(impl_->format); rc < 0) {
    return IoError(fmt::format("writing the trailer of {}: {}", impl_->path.string(), AvError(rc)));
  }
  if (int rc = avio_closep(&impl_->format->pb); rc < 0) {
    return IoError(fmt::format("closing {}: {}", impl_->temp_path.string(), AvError(rc)));
  }
  std::error_code ec;
  std::filesystem::rename(impl_->temp_path, impl_->path, ec);
  if (ec) return IoError(fmt::format("renaming {} to {}: {}", impl_->temp_path.string(), impl_->path.string(),
                                     ec.message()));
  impl_->closed = true;
  return Status::Ok();
}

Status WritePng(const RgbFrame& frame, const std::filesystem::path& path) {
  const AVCodec* png = avcodec_find_encoder(AV_CODEC_ID_PNG);
  if (!png) return FailedPreconditionError("this FFmpeg build has no PNG encoder");
  std::unique_ptr<AVCodecContext, CodecContextDeleter> c(avcodec_alloc_context3(png));
  c->pix_fmt = AV_PIX_FMT_RGB24;
  c->width = frame.width;
  c->height = frame.height;
  c->time_base = AVRational{1, 1};
  if (int rc = avcodec_open2(c.get(), png, nullptr); rc < 0) return InternalError("opening png: " + AvError(rc));
  std::unique_ptr<AVFrame, FrameDeleter> f(av_frame_alloc());
  f->format = AV_PIX_FMT_RGB24;
  f->width = frame.width;
  f->height = frame.height;
  if (int rc = av_frame_get_buffer(f.get(), 0); rc < 0) return InternalError("av_frame_get_buffer: " + AvError(rc));
  for (int y = 0; y < frame.height; ++y) {
    std::copy(frame.row(y), frame.row(y) + size_t(frame.width) * 3, f->data[0] + size_t(y) * f->linesize[0]);
  }
  std::unique_ptr<AVPacket, PacketDeleter> packet(av_packet_alloc());
  if (int rc = avcodec_send_frame(c.get(), f.get()); rc < 0) return InternalError("png: " + AvError(rc));
  if (int rc = avcodec_receive_packet(c.get(), packet.get()); rc < 0) return InternalError("png: " + AvError(rc));
  return WriteFileAtomically(path, std::string_view(reinterpret_cast<const char*>(packet->data), packet->size));
}

}  // namespace rqf
