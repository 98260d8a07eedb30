#include "armlab/host/vision/frame_source.hpp"

#include <cstdint>
#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "armlab/common/error.hpp"
#include "armlab/common/recording.hpp"
#include "armlab/io/framed_client.hpp"
#include "camera.pb.h"

namespace armlab::host::vision {

namespace pb = armlab::camera::v1;

cv::Matx33d camera_matrix(const Intrinsics& k) noexcept {
  return {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1};
}

cv::Mat distortion_mat(const Intrinsics& k) {
  cv::Mat d(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) d.at<double>(0, i) = k.distortion[static_cast<std::size_t>(i)];
  return d;
}

// ---- TwinFrameSource ------------------------------------------------------------------------

struct TwinFrameSource::Impl {
  io::FramedClient client;
  std::chrono::milliseconds timeout;
  std::uint64_t malformed = 0;
  std::uint64_t delivered = 0;

  Impl(const std::string& host, std::uint16_t port, std::chrono::milliseconds t)
      : client("armlab-hil camera", host, port, t, 64U << 20), timeout(t) {}
};

namespace {

bool to_frame(const pb::CameraFrame& f, FrameData& out) {
  const auto& in = f.intrinsics();
  constexpr auto kMaxSide = static_cast<std::uint32_t>(armlab::camera::kMaxImageSide);
  if (in.width() == 0 || in.height() == 0 || in.width() > kMaxSide || in.height() > kMaxSide)
    return false;
  if (in.distortion_size() != 0 && in.distortion_size() != 5) return false;
  const int w = static_cast<int>(in.width()), h = static_cast<int>(in.height());
  const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (f.colour_bgr().size() != pixels * 3 || f.depth_mm().size() != pixels * 2) return false;
  Intrinsics k;
  k.width = w;
  k.height = h;
  k.fx = in.fx();
  k.fy = in.fy();
  k.cx = in.cx();
  k.cy = in.cy();
  for (int i = 0; i < in.distortion_size(); ++i)
    k.distortion[static_cast<std::size_t>(i)] = in.distortion(i);
  try {
    camera::validate(k, "camera frame intrinsics");  // NaN or a centre off the image: skipped
  } catch (const ConfigError&) {
    return false;
  }
  out.intrinsics = k;
  out.colour.create(h, w, CV_8UC3);
  std::memcpy(out.colour.data, f.colour_bgr().data(), pixels * 3);
  out.depth.create(h, w, CV_16UC1);
  const auto* src = reinterpret_cast<const unsigned char*>(f.depth_mm().data());
  auto* dst = out.depth.ptr<std::uint16_t>();
  for (std::size_t i = 0; i < pixels; ++i)
    dst[i] = static_cast<std::uint16_t>(src[2 * i] | (src[2 * i + 1] << 8));  // little-endian
  out.index = f.index();
  out.stamp = static_cast<double>(f.stamp_ns()) * 1e-9;
  return true;
}

std::pair<std::string, std::uint16_t> split_host_port(const std::string& host_port) {
  const std::size_t colon = host_port.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == host_port.size())
    throw ConfigError("camera address '" + host_port + "': expected HOST:PORT");
  const std::string port_text = host_port.substr(colon + 1);
  std::size_t used = 0;
  long port = -1;
  try {
    port = std::stol(port_text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != port_text.size() || port < 1 || port > 65535)
    throw ConfigError("camera address '" + host_port + "': port '" + port_text +
                      "' is not in 1..65535");
  return {host_port.substr(0, colon), static_cast<std::uint16_t>(port)};
}

}  // namespace

bool decode_camera_frame(std::string_view message, FrameData& out) {
  pb::CameraFrame f;
  return f.ParseFromArray(message.data(), static_cast<int>(message.size())) && to_frame(f, out);
}

TwinFrameSource::TwinFrameSource(const std::string& host_port, std::chrono::milliseconds timeout)
    : TwinFrameSource(split_host_port(host_port).first, split_host_port(host_port).second,
                      timeout) {}

TwinFrameSource::TwinFrameSource(const std::string& host, std::uint16_t port,
                                 std::chrono::milliseconds timeout)
    : impl_(std::make_unique<Impl>(host, port, timeout)) {
  pb::CameraSubscribe sub;
  sub.set_colour(true);
  sub.set_depth(true);
  impl_->client.send(sub);
}

TwinFrameSource::~TwinFrameSource() = default;

std::uint64_t TwinFrameSource::malformed() const noexcept {
  return impl_->malformed;
}

std::optional<FrameData> TwinFrameSource::next() {
  if (impl_->delivered > 0) {
    // A camera on request (lockstep) sends one frame per CameraSubscribe; a streaming one
    // takes the repeat as the same subscription.
    pb::CameraSubscribe sub;
    sub.set_colour(true);
    sub.set_depth(true);
    impl_->client.send(sub);
  }
  for (;;) {
    pb::CameraFrame f;
    const io::FramedClient::Read r = impl_->client.read(f, impl_->timeout);
    if (r == io::FramedClient::Read::kTimeout) {
      throw IoError(impl_->client.where() + ": no camera frame within " +
                    std::to_string(impl_->timeout.count()) + " ms");
    }
    FrameData out;
    if (r == io::FramedClient::Read::kUnparsed || !to_frame(f, out)) {
      ++impl_->malformed;  // skip it; the stream's framing is intact
      continue;
    }
    ++impl_->delivered;
    return out;
  }
}

// ---- FolderFrameSource ----------------------------------------------------------------------
// The folder's layout and the JSON are armlab/common/recording.hpp's; the PNGs are read here.

namespace {

FrameData camera_part(const recording::FrameRecord& r) {
  FrameData out;
  out.intrinsics = r.intrinsics;
  out.index = r.index;
  out.stamp = r.stamp;
  out.joints = r.joints;
  out.gripper = r.gripper;
  out.finger_offset = r.finger_offset;
  return out;
}

}  // namespace

FrameData parse_recorded_frame(const std::string& json_text, const std::string& where,
                               std::uint64_t index) {
  return camera_part(recording::parse_frame_json(json_text, where, index));
}

FolderFrameSource::FolderFrameSource(std::filesystem::path dir)
    : dir_(std::move(dir)), indices_(recording::list_frames(dir_)) {}

std::optional<FrameData> FolderFrameSource::next() {
  if (position_ >= indices_.size()) return std::nullopt;
  return read(indices_[position_++]);
}

FrameData FolderFrameSource::read(std::uint64_t index) const {
  const recording::FrameFiles files = recording::frame_files(dir_, index);
  const std::string base = recording::frame_basename(index);
  if (!std::filesystem::exists(files.json))
    throw IoError("recorded folder " + dir_.string() + ": no frame " + std::to_string(index) +
                  " (" + base + ".json; " + std::to_string(indices_.size()) +
                  " frames listed, indices " + std::to_string(indices_.front()) + ".." +
                  std::to_string(indices_.back()) + ")");
  FrameData out = camera_part(recording::read_frame_json(files.json, index));
  if (!std::filesystem::exists(files.colour))
    throw IoError("recorded frame: missing " + files.colour.string());
  if (!std::filesystem::exists(files.depth))
    throw IoError("recorded frame: missing " + files.depth.string());
  out.colour = cv::imread(files.colour.string(), cv::IMREAD_UNCHANGED);
  if (out.colour.empty() || out.colour.type() != CV_8UC3)
    throw ConfigError("recorded frame: " + files.colour.string() +
                      " is not an 8-bit 3-channel PNG");
  out.depth = cv::imread(files.depth.string(), cv::IMREAD_UNCHANGED);
  if (out.depth.empty() || out.depth.type() != CV_16UC1)
    throw ConfigError("recorded frame: " + files.depth.string() +
                      " is not a 16-bit single-channel PNG");
  if (out.colour.cols != out.intrinsics.width || out.colour.rows != out.intrinsics.height ||
      out.depth.size() != out.colour.size())
    throw ConfigError(
        "recorded frame " + base + ": image sizes " + std::to_string(out.colour.cols) + "x" +
        std::to_string(out.colour.rows) + " (colour), " + std::to_string(out.depth.cols) + "x" +
        std::to_string(out.depth.rows) + " (depth) disagree with the JSON's " +
        std::to_string(out.intrinsics.width) + "x" + std::to_string(out.intrinsics.height));
  return out;
}

}  // namespace armlab::host::vision
