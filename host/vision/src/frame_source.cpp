#include "armlab/host/vision/frame_source.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "armlab/common/error.hpp"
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

namespace {

std::string basename(std::uint64_t index) {
  std::ostringstream s;
  s << "frame_";
  s.width(6);
  s.fill('0');
  s << index;
  return s.str();
}

}  // namespace

namespace {

// A field that must be a whole number within lo..hi: a JSON number with a fraction or out of
// range (1e300 as a width) is refused, never cast.
std::int64_t whole_number(const nlohmann::json& parent, const char* name, std::int64_t lo,
                          std::int64_t hi, const std::string& where) {
  const nlohmann::json& v = parent.at(name);
  const bool fits = v.is_number_unsigned()
                        ? v.get<std::uint64_t>() <= static_cast<std::uint64_t>(hi)
                        : v.is_number_integer();
  if (!fits || v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi)
    throw ConfigError(where + "." + name + ": " + v.dump() + " is not a whole number in " +
                      std::to_string(lo) + ".." + std::to_string(hi));
  return v.get<std::int64_t>();
}

}  // namespace

FrameData parse_recorded_frame(const std::string& json_text, const std::string& where,
                               std::uint64_t index) {
  FrameData out;
  try {
    const nlohmann::json j = nlohmann::json::parse(json_text);
    const nlohmann::json& k = j.at("intrinsics");
    const std::string at = where + ": intrinsics";
    out.intrinsics.width =
        static_cast<int>(whole_number(k, "width", 1, armlab::camera::kMaxImageSide, at));
    out.intrinsics.height =
        static_cast<int>(whole_number(k, "height", 1, armlab::camera::kMaxImageSide, at));
    out.intrinsics.fx = k.at("fx").get<double>();
    out.intrinsics.fy = k.at("fy").get<double>();
    out.intrinsics.cx = k.at("cx").get<double>();
    out.intrinsics.cy = k.at("cy").get<double>();
    if (k.contains("distortion")) {
      const auto& d = k.at("distortion");
      if (!d.is_array() || d.size() != 5)
        throw ConfigError(where + ": intrinsics.distortion: expected 5 numbers");
      for (std::size_t i = 0; i < 5; ++i) out.intrinsics.distortion[i] = d[i].get<double>();
    }
    camera::validate(out.intrinsics, at);
    if (j.contains("index") && !j.at("index").is_number_unsigned())
      throw ConfigError(where + ": index: " + j.at("index").dump() + " is not a frame number");
    out.index = j.contains("index") ? j.at("index").get<std::uint64_t>() : index;
    out.stamp = j.contains("stamp_s") ? j.at("stamp_s").get<double>() : 0.0;
    if (j.contains("joints")) {
      const auto& q = j.at("joints");
      if (!q.is_array() || q.size() != kin::kArmJoints)
        throw ConfigError(where + ": joints: expected " + std::to_string(kin::kArmJoints) +
                          " angles [rad], got " + q.dump());
      kin::JointAngles angles{};
      for (std::size_t i = 0; i < angles.size(); ++i) angles[i] = q[i].get<double>();
      out.joints = angles;
    }
    if (j.contains("gripper")) out.gripper = j.at("gripper").get<double>();
    if (j.contains("finger_offset")) out.finger_offset = j.at("finger_offset").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(where + ": " + e.what());
  }
  return out;
}

FolderFrameSource::FolderFrameSource(std::filesystem::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir_, ec))
    throw ConfigError("recorded folder " + dir_.string() + ": not a directory");
  for (const auto& entry : std::filesystem::directory_iterator(dir_, ec)) {
    const std::string name = entry.path().filename().string();
    // frame_NNNNNN.json
    if (name.size() < 12 || name.rfind("frame_", 0) != 0 || entry.path().extension() != ".json")
      continue;
    const std::string digits = name.substr(6, name.size() - 11);
    if (digits.empty() ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    indices_.push_back(std::stoull(digits));
  }
  if (ec) throw IoError("recorded folder " + dir_.string() + ": " + ec.message());
  if (indices_.empty())
    throw ConfigError("recorded folder " + dir_.string() + ": no frame_NNNNNN.json files");
  std::sort(indices_.begin(), indices_.end());
}

std::optional<FrameData> FolderFrameSource::next() {
  if (position_ >= indices_.size()) return std::nullopt;
  return read(indices_[position_++]);
}

FrameData FolderFrameSource::read(std::uint64_t index) const {
  const std::string base = basename(index);
  const std::filesystem::path json_path = dir_ / (base + ".json");
  const std::filesystem::path colour_path = dir_ / (base + "_colour.png");
  const std::filesystem::path depth_path = dir_ / (base + "_depth.png");
  std::ifstream in(json_path);
  if (!in && !std::filesystem::exists(json_path))
    throw IoError("recorded folder " + dir_.string() + ": no frame " + std::to_string(index) +
                  " (" + base + ".json; " + std::to_string(indices_.size()) +
                  " frames listed, indices " + std::to_string(indices_.front()) + ".." +
                  std::to_string(indices_.back()) + ")");
  if (!in) throw IoError("recorded frame: cannot read " + json_path.string());
  std::stringstream text;
  text << in.rdbuf();
  FrameData out = parse_recorded_frame(text.str(), json_path.string(), index);
  if (!std::filesystem::exists(colour_path))
    throw IoError("recorded frame: missing " + colour_path.string());
  if (!std::filesystem::exists(depth_path))
    throw IoError("recorded frame: missing " + depth_path.string());
  out.colour = cv::imread(colour_path.string(), cv::IMREAD_UNCHANGED);
  if (out.colour.empty() || out.colour.type() != CV_8UC3)
    throw ConfigError("recorded frame: " + colour_path.string() + " is not an 8-bit 3-channel PNG");
  out.depth = cv::imread(depth_path.string(), cv::IMREAD_UNCHANGED);
  if (out.depth.empty() || out.depth.type() != CV_16UC1)
    throw ConfigError("recorded frame: " + depth_path.string() +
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
