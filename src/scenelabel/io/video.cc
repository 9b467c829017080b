#include "scenelabel/io/video.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include "scenelabel/util/error.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

std::string AvError(int code) {
  char buffer[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, buffer, sizeof(buffer));
  return buffer;
}

void QuietFfmpeg() { av_log_set_level(AV_LOG_FATAL); }

}  // namespace

struct VideoReader::Impl {
  std::string path;
  Options options;
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVPacket* packet = nullptr;
  AVFrame* frame = nullptr;
  SwsContext* sws = nullptr;
  int stream_index = -1;
  bool flushing = false;
  bool finished = false;
  long long frames_read = 0;
  int out_width = 0;
  int out_height = 0;

  ~Impl() {
    sws_freeContext(sws);
    av_frame_free(&frame);
    av_packet_free(&packet);
    avcodec_free_context(&codec);
    avformat_close_input(&format);
  }

  [[noreturn]] void Fail(const std::string& message) const {
    throw InputError(path, "frame " + std::to_string(frames_read), message);
  }

  // Returns true when a frame was received into `frame`.
  bool ReceiveFrame() {
    while (true) {
      const int got = avcodec_receive_frame(codec, frame);
      if (got == 0) return true;
      if (got == AVERROR_EOF) {
        finished = true;
        return false;
      }
      if (got != AVERROR(EAGAIN)) Fail("expected decodable HEVC video, got " + AvError(got));
      if (flushing) {
        finished = true;
        return false;
      }
      const int read = av_read_frame(format, packet);
      if (read == AVERROR_EOF) {
        flushing = true;
        avcodec_send_packet(codec, nullptr);
        continue;
      }
      if (read < 0)
        Fail("expected the rest of the video, got a read error (" + AvError(read) + ")");
      if (packet->stream_index == stream_index) {
        const int sent = avcodec_send_packet(codec, packet);
        av_packet_unref(packet);
        if (sent < 0 && sent != AVERROR(EAGAIN)) {
          Fail("expected decodable HEVC video, got corrupt data (" + AvError(sent) + ")");
        }
      } else {
        av_packet_unref(packet);
      }
    }
  }
};

VideoReader::VideoReader(const fs::path& path, const Options& options)
    : impl_(std::make_unique<Impl>()) {
  QuietFfmpeg();
  impl_->path = path.string();
  impl_->options = options;
  if (!fs::exists(path)) throw InputError(path.string(), "", "file not found");
  int rc = avformat_open_input(&impl_->format, impl_->path.c_str(), nullptr, nullptr);
  if (rc < 0) {
    impl_->format = nullptr;
    throw InputError(impl_->path, "",
                     "expected an MP4 video, got a file FFmpeg cannot open (" + AvError(rc) +
                         "; truncated or not a video)");
  }
  rc = avformat_find_stream_info(impl_->format, nullptr);
  if (rc < 0) throw InputError(impl_->path, "", "expected a video stream, got " + AvError(rc));
  const AVCodec* decoder = nullptr;
  impl_->stream_index = av_find_best_stream(impl_->format, AVMEDIA_TYPE_VIDEO, -1, -1, &decoder, 0);
  if (impl_->stream_index < 0 || decoder == nullptr) {
    throw InputError(impl_->path, "", "expected a video stream, got none");
  }
  AVStream* stream = impl_->format->streams[impl_->stream_index];
  if (options.require_hevc && stream->codecpar->codec_id != AV_CODEC_ID_HEVC) {
    throw InputError(impl_->path, "",
                     std::string("expected HEVC (H.265) video, got ") +
                         avcodec_get_name(stream->codecpar->codec_id));
  }
  impl_->codec = avcodec_alloc_context3(decoder);
  avcodec_parameters_to_context(impl_->codec, stream->codecpar);
  impl_->codec->thread_count = options.threads;
  impl_->codec->thread_type = FF_THREAD_FRAME | FF_THREAD_SLICE;
  rc = avcodec_open2(impl_->codec, decoder, nullptr);
  if (rc < 0) throw InputError(impl_->path, "", "cannot open the decoder: " + AvError(rc));
  if (impl_->codec->width <= 0 || impl_->codec->height <= 0) {
    throw InputError(impl_->path, "", "expected a video with a frame size, got none");
  }
  impl_->packet = av_packet_alloc();
  impl_->frame = av_frame_alloc();
  impl_->out_width = options.output_width > 0 ? options.output_width : impl_->codec->width;
  impl_->out_height = options.output_height > 0 ? options.output_height : impl_->codec->height;
}

VideoReader::~VideoReader() = default;

int VideoReader::width() const { return impl_->codec->width; }
int VideoReader::height() const { return impl_->codec->height; }
double VideoReader::fps() const {
  const AVRational r = impl_->format->streams[impl_->stream_index]->avg_frame_rate;
  return r.den > 0 ? av_q2d(r) : 0.0;
}
long long VideoReader::frame_count() const {
  const long long n = impl_->format->streams[impl_->stream_index]->nb_frames;
  return n > 0 ? n : -1;
}
std::string VideoReader::codec_name() const { return avcodec_get_name(impl_->codec->codec_id); }
long long VideoReader::frames_read() const { return impl_->frames_read; }

bool VideoReader::Read(cv::Mat* bgr) {
  if (impl_->finished || !impl_->ReceiveFrame()) return false;
  AVFrame* f = impl_->frame;
  impl_->sws = sws_getCachedContext(
      impl_->sws, f->width, f->height, static_cast<AVPixelFormat>(f->format), impl_->out_width,
      impl_->out_height, AV_PIX_FMT_BGR24, (impl_->out_width == f->width) ? SWS_POINT : SWS_AREA,
      nullptr, nullptr, nullptr);
  SL_CHECK(impl_->sws != nullptr);
  bgr->create(impl_->out_height, impl_->out_width, CV_8UC3);
  uint8_t* dst[1] = {bgr->data};
  int dst_stride[1] = {static_cast<int>(bgr->step[0])};
  sws_scale(impl_->sws, f->data, f->linesize, 0, f->height, dst, dst_stride);
  av_frame_unref(f);
  ++impl_->frames_read;
  return true;
}

struct VideoWriter::Impl {
  std::string path;
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  long long next_pts = 0;
  bool closed = false;

  ~Impl() {
    sws_freeContext(sws);
    av_frame_free(&frame);
    av_packet_free(&packet);
    avcodec_free_context(&codec);
    if (format != nullptr) {
      if (format->pb != nullptr) avio_closep(&format->pb);
      avformat_free_context(format);
    }
  }

  void Drain(bool flush) {
    const int sent = avcodec_send_frame(codec, flush ? nullptr : frame);
    if (sent < 0) throw InputError(path, "", "HEVC encoder failed: " + AvError(sent));
    while (true) {
      const int got = avcodec_receive_packet(codec, packet);
      if (got == AVERROR(EAGAIN) || got == AVERROR_EOF) return;
      if (got < 0) throw InputError(path, "", "HEVC encoder failed: " + AvError(got));
      av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      const int written = av_interleaved_write_frame(format, packet);
      if (written < 0) throw InputError(path, "", "cannot be written: " + AvError(written));
    }
  }
};

VideoWriter::VideoWriter(const fs::path& path, int width, int height, const Options& options)
    : impl_(std::make_unique<Impl>()) {
  QuietFfmpeg();
  impl_->path = path.string();
  const AVCodec* encoder = avcodec_find_encoder_by_name(options.encoder.c_str());
  if (encoder == nullptr) {
    throw InputError(impl_->path, "", "FFmpeg has no " + options.encoder + " encoder");
  }
  const bool x265 = options.encoder == "libx265";
  int rc = avformat_alloc_output_context2(&impl_->format, nullptr, "mp4", impl_->path.c_str());
  if (rc < 0) throw InputError(impl_->path, "", "cannot create MP4: " + AvError(rc));
  impl_->stream = avformat_new_stream(impl_->format, nullptr);
  impl_->codec = avcodec_alloc_context3(encoder);
  const int fps_num = static_cast<int>(std::lround(options.fps * 1000));
  impl_->codec->width = width;
  impl_->codec->height = height;
  impl_->codec->pix_fmt = AV_PIX_FMT_YUV420P;
  impl_->codec->time_base = AVRational{1000, fps_num};
  impl_->codec->framerate = AVRational{fps_num, 1000};
  if (impl_->format->oformat->flags & AVFMT_GLOBALHEADER) {
    impl_->codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  }
  if (x265) {
    av_opt_set(impl_->codec->priv_data, "preset", options.preset.c_str(), 0);
    av_opt_set(impl_->codec->priv_data, "crf", std::to_string(options.crf).c_str(), 0);
    av_opt_set(impl_->codec->priv_data, "x265-params", "log-level=error", 0);
  }
  rc = avcodec_open2(impl_->codec, encoder, nullptr);
  if (rc < 0) throw InputError(impl_->path, "", "cannot open the HEVC encoder: " + AvError(rc));
  avcodec_parameters_from_context(impl_->stream->codecpar, impl_->codec);
  if (x265) impl_->stream->codecpar->codec_tag = MKTAG('h', 'v', 'c', '1');  // as iPhones write it
  impl_->stream->time_base = impl_->codec->time_base;
  impl_->stream->avg_frame_rate = impl_->codec->framerate;
  rc = avio_open(&impl_->format->pb, impl_->path.c_str(), AVIO_FLAG_WRITE);
  if (rc < 0) throw InputError(impl_->path, "", "cannot be written: " + AvError(rc));
  rc = avformat_write_header(impl_->format, nullptr);
  if (rc < 0) throw InputError(impl_->path, "", "cannot write the MP4 header: " + AvError(rc));
  impl_->frame = av_frame_alloc();
  impl_->frame->format = AV_PIX_FMT_YUV420P;
  impl_->frame->width = width;
  impl_->frame->height = height;
  av_frame_get_buffer(impl_->frame, 0);
  impl_->packet = av_packet_alloc();
  impl_->sws = sws_getContext(width, height, AV_PIX_FMT_BGR24, width, height, AV_PIX_FMT_YUV420P,
                              SWS_BILINEAR, nullptr, nullptr, nullptr);
}

VideoWriter::~VideoWriter() {
  try {
    Close();
  } catch (...) {
    // Destructors must not throw; Close() reports errors when called explicitly.
  }
}

void VideoWriter::Write(const cv::Mat& bgr) {
  SL_CHECK(!impl_->closed);
  SL_CHECK(bgr.type() == CV_8UC3 && bgr.cols == impl_->codec->width &&
           bgr.rows == impl_->codec->height);
  av_frame_make_writable(impl_->frame);
  const uint8_t* src[1] = {bgr.data};
  const int src_stride[1] = {static_cast<int>(bgr.step[0])};
  sws_scale(impl_->sws, src, src_stride, 0, bgr.rows, impl_->frame->data, impl_->frame->linesize);
  impl_->frame->pts = impl_->next_pts++;
  impl_->Drain(false);
}

void VideoWriter::Close() {
  if (impl_->closed) return;
  impl_->closed = true;
  impl_->Drain(true);
  const int rc = av_write_trailer(impl_->format);
  if (rc < 0) throw InputError(impl_->path, "", "cannot finish the MP4: " + AvError(rc));
}

}  // namespace scenelabel
