// The workspace twin end to end: armlab-hil's world, its camera stream and recordings, and
// the arm driven through armlab-controller and armlab-host picking a block and stacking it.
#include <gtest/gtest.h>

#include <algorithm>
#include <asio.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "armlab/common/framing.hpp"
#include "armlab/hil/camera.hpp"
#include "armlab/hil/recorder.hpp"
#include "camera.pb.h"
#include "support/controller_fixture.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;

const char* kTwoBlocks =
    "blocks:\n"
    "  - {id: 1, colour: red, size: 0.025, x: 0.15, y: 0.20, yaw: 0.2}\n"
    "  - {id: 2, colour: blue, size: 0.025, x: -0.10, y: 0.25, yaw: -0.3}\n";

const hil::v1::BlockState& block(const hil::v1::WorldState& w, int id) {
  for (const auto& b : w.blocks()) {
    if (b.id() == id) return b;
  }
  throw std::runtime_error("no block " + std::to_string(id));
}

class TwinTest : public ControllerTest {
 protected:
  int run_host(std::vector<std::string> rest, std::chrono::milliseconds timeout = 30s) {
    std::vector<std::string> a{"--config", std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml",
                               "--controller", "127.0.0.1:" + std::to_string(port_)};
    a.insert(a.end(), rest.begin(), rest.end());
    ChildProcess p(ARMLAB_HOST_EXE, a);
    const auto rc = p.wait_exit(timeout);
    output_ += p.output();
    return rc ? *rc : -1;
  }
  std::string output_;
};

TEST_F(TwinTest, TheArmPicksABlockAndStacksItOnAnother) {
  hil_control_->load_scene_yaml(kTwoBlocks);
  ASSERT_EQ(run_host({"pick", "150", "200", "25", "--yaw", "11.46"}), 0) << output_;
  const auto held = hil_control_->world();
  EXPECT_EQ(held.held(), 1) << output_;
  // The pads rest on the block's faces: 25 mm apart.
  EXPECT_NEAR(held.finger_offset() - config_.gripper.pad_thickness, 0.0125, 5e-4);
  // The gripper servo stalls on the block: still, and loaded (Present Load [0.1 %] of the
  // XL430 under the closing PWM).
  const auto bus = hil_control_->state();
  for (const auto& sv : bus.servos()) {
    if (sv.joint() != config_.gripper.joint) continue;
    EXPECT_FALSE(sv.moving());
    EXPECT_GT(std::abs(sv.present_current()), 200) << "load " << sv.present_current();
  }
  ASSERT_EQ(run_host({"place", "-100", "250", "25", "--yaw", "-17.19"}), 0) << output_;
  const auto w = hil_control_->world();
  const auto& b1 = block(w, 1);
  const auto& b2 = block(w, 2);
  EXPECT_EQ(w.held(), -1);
  EXPECT_EQ(b1.level(), 1) << output_;
  EXPECT_EQ(b1.support(), 2);
  EXPECT_NEAR(b1.z(), 0.025 + 0.0125, 1e-6);
  const double off = std::hypot(b1.x() - b2.x(), b1.y() - b2.y());
  EXPECT_LT(off, 0.003) << "stacked " << off * 1e3 << " mm off the centre of block 2";
  EXPECT_EQ(w.events().grasps(), 1U);
  EXPECT_EQ(w.events().releases(), 1U);
  EXPECT_EQ(w.events().knocks(), 0U);
  EXPECT_EQ(w.events().topples(), 0U);
}

TEST_F(TwinTest, AnInvalidSceneIsRefusedAndTheOldOneStays) {
  hil_control_->load_scene_yaml(kTwoBlocks);
  try {
    hil_control_->load_scene_yaml(
        "blocks:\n  - {id: 1, colour: red, size: 0.025, x: 0.1, y: 0.2}\n"
        "  - {id: 2, colour: red, size: 0.025, x: 0.11, y: 0.2}\n");
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("block 2 overlaps block 1"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(hil_control_->world().blocks_size(), 2);
  EXPECT_NEAR(block(hil_control_->world(), 2).x(), -0.10, 1e-9);
}

TEST_F(TwinTest, ARandomSceneAboveTheLimitIsRefusedNamingItAndTheOldOneStays) {
  // Given a scene of two blocks
  hil_control_->load_scene_yaml(kTwoBlocks);
  // When a random scene of a million blocks is asked for
  try {
    hil_control_->load_random_scene({.seed = 3, .blocks = 1000000});
    FAIL() << "accepted";
  } catch (const Error& e) {
    // Then it is refused naming the value and the limit, not placed block by block
    const std::string m = e.what();
    EXPECT_NE(m.find("random.blocks 1000000 is above the limit of 64 objects"), std::string::npos)
        << m;
    EXPECT_EQ(m.find("no room"), std::string::npos) << m;
  }
  // And so is one whose blocks and distractors together exceed it
  try {
    hil_control_->load_random_scene({.seed = 3, .blocks = 60, .distractors = 10});
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("more than the limit of 64 objects"), std::string::npos)
        << e.what();
  }
  // And the old scene stays
  const auto w = hil_control_->world();
  EXPECT_EQ(w.blocks_size(), 2);
  EXPECT_NEAR(block(w, 2).x(), -0.10, 1e-9);
  // While the limit itself is accepted
  hil_control_->load_random_scene({.seed = 3, .blocks = 56, .distractors = 8});
  EXPECT_EQ(hil_control_->world().blocks_size(), 64);
}

// Reads length-delimited CameraFrame messages from the camera port.
class CameraClient {
 public:
  explicit CameraClient(std::uint16_t port) : socket_(io_) {
    socket_.connect(asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    camera::v1::CameraSubscribe sub;
    sub.set_colour(true);
    sub.set_depth(true);
    std::string out;
    append_frame(out, sub.SerializeAsString());
    asio::write(socket_, asio::buffer(out));
  }
  camera::v1::CameraFrame next() {
    std::array<char, 65536> buf{};
    std::string_view payload;
    for (;;) {
      const auto s = decoder_.next(payload);
      if (s == FrameDecoder::Status::kFrame) break;
      if (s != FrameDecoder::Status::kNeedMore) throw std::runtime_error("bad camera stream");
      const std::size_t n = socket_.read_some(asio::buffer(buf));
      decoder_.feed(std::span<const char>(buf.data(), n));
    }
    camera::v1::CameraFrame f;
    if (!f.ParseFromArray(payload.data(), static_cast<int>(payload.size())))
      throw std::runtime_error("camera frame does not parse");
    return f;
  }

 private:
  asio::io_context io_;
  asio::ip::tcp::socket socket_;
  FrameDecoder decoder_{64U << 20};
};

TEST(TwinCamera, FramesStreamAndRecordWithTheirGroundTruth) {
  TempDir dir;
  const std::string scene = dir.path() + "/scene.yaml";
  std::ofstream(scene) << kTwoBlocks;
  const std::string record = dir.path() + "/frames";
  HilProcess hil({"--scene", scene, "--camera", "127.0.0.1:0", "--record", record, "--fps", "4"});
  const auto line = hil.process->wait_for_line("armlab-hil: camera ", 10s);
  ASSERT_TRUE(line) << hil.process->output();
  CameraClient client(static_cast<std::uint16_t>(std::stoi(line->substr(line->rfind(':') + 1))));
  const camera::v1::CameraFrame f = client.next();
  const hil::CameraConfig cc = hil::load_camera_config(hil::default_camera_config_path());
  ASSERT_EQ(f.intrinsics().width(), static_cast<std::uint32_t>(cc.intrinsics.width));
  ASSERT_EQ(f.intrinsics().height(), static_cast<std::uint32_t>(cc.intrinsics.height));
  EXPECT_DOUBLE_EQ(f.intrinsics().fx(), cc.intrinsics.fx);
  ASSERT_EQ(f.colour_bgr().size(),
            static_cast<std::size_t>(cc.intrinsics.width * cc.intrinsics.height * 3));
  ASSERT_EQ(f.depth_mm().size(),
            static_cast<std::size_t>(cc.intrinsics.width * cc.intrinsics.height * 2));
  const camera::v1::CameraFrame g = client.next();
  EXPECT_GT(g.index(), f.index());
  EXPECT_GT(g.stamp_ns(), f.stamp_ns());
  // The depth at block 1's top-face centre is its distance along the optical axis.
  const hil::CameraRenderer renderer(cc, hil::load_board(hil::default_board_path()));
  const Eigen::Vector3d top(0.15, 0.20, 0.025);
  const auto px = renderer.project(top);
  ASSERT_TRUE(px);
  const double expected_mm = (renderer.camera_from_world() * top).z() * 1e3;
  std::vector<int> around;
  const auto depth_at = [&](int u, int v) {
    const std::size_t i =
        2 * (static_cast<std::size_t>(v) * static_cast<std::size_t>(cc.intrinsics.width) +
             static_cast<std::size_t>(u));
    return static_cast<int>(static_cast<unsigned char>(g.depth_mm()[i])) |
           (static_cast<int>(static_cast<unsigned char>(g.depth_mm()[i + 1])) << 8);
  };
  for (int dv = -2; dv <= 2; ++dv) {
    for (int du = -2; du <= 2; ++du) {
      const int d = depth_at(static_cast<int>(std::lround(px->x())) + du,
                             static_cast<int>(std::lround(px->y())) + dv);
      if (d > 0) around.push_back(d);
    }
  }
  ASSERT_GT(around.size(), 10U);
  std::nth_element(around.begin(), around.begin() + static_cast<long>(around.size() / 2),
                   around.end());
  EXPECT_NEAR(around[around.size() / 2], expected_mm, 4.0) << "median depth at the block top";
  // Recorded frames: colour 8-bit BGR, depth 16-bit grey, and the truth beside them.
  for (int k = 0; k < 100 && !std::filesystem::exists(record + "/frame_000002.json"); ++k)
    std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(std::filesystem::exists(record + "/frame_000001.json"));
  const auto ihdr = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::array<unsigned char, 26> h{};
    in.read(reinterpret_cast<char*>(h.data()), h.size());
    return std::pair<int, int>{h[24], h[25]};  // bit depth, colour type
  };
  EXPECT_EQ(ihdr(record + "/frame_000001_colour.png"), (std::pair<int, int>{8, 2}));
  EXPECT_EQ(ihdr(record + "/frame_000001_depth.png"), (std::pair<int, int>{16, 0}));
  std::ifstream js(record + "/frame_000001.json");
  const nlohmann::json truth = nlohmann::json::parse(js);
  ASSERT_EQ(truth["blocks"].size(), 2U);
  EXPECT_EQ(truth["blocks"][0]["colour"], "red");
  EXPECT_NEAR(truth["blocks"][0]["top_centre"][2].get<double>(), 0.025, 1e-9);
  EXPECT_EQ(truth["intrinsics"]["width"], cc.intrinsics.width);
}

}  // namespace
}  // namespace armlab::test

namespace armlab::test {
namespace {

TEST(TwinCamera, CalibrateOnTheLiveCameraFindsTheMountAndWritesABirdsEyeView) {
  TempDir dir;
  HilProcess hil({"--camera", "127.0.0.1:0", "--fps", "4"});
  const auto line = hil.process->wait_for_line("armlab-hil: camera ", 10s);
  ASSERT_TRUE(line) << hil.process->output();
  const std::string camera = line->substr(line->rfind(' ') + 1);
  const std::string cal = dir.path() + "/calibration.yaml";
  ChildProcess p(ARMLAB_HOST_EXE, {"--json", "calibrate", "--camera", camera, "--out", cal});
  ASSERT_EQ(p.wait_exit(30s), 0) << p.output();
  const auto brace = p.output().find('{');
  ASSERT_NE(brace, std::string::npos) << p.output();
  const nlohmann::json j = nlohmann::json::parse(p.output().substr(brace));
  const hil::CameraConfig cc = hil::load_camera_config(hil::default_camera_config_path());
  const Eigen::Vector3d truth = cc.world_from_camera.translation() * 1e3;
  const Eigen::Vector3d got(j["position_mm"][0].get<double>(), j["position_mm"][1].get<double>(),
                            j["position_mm"][2].get<double>());
  EXPECT_LT((got - truth).norm(), 2.0)
      << "calibrated " << got.transpose() << " mm, mount " << truth.transpose() << " mm";
  EXPECT_LT(j["reprojection_rms_px"].get<double>(), 0.5);
  EXPECT_EQ(j["tags_used"].size(), 4U);
  ASSERT_TRUE(std::filesystem::exists(cal));
  const std::string png = dir.path() + "/birdseye.png";
  ChildProcess b(ARMLAB_HOST_EXE,
                 {"birdseye", png, "--calibration", cal, "--camera", camera, "--scale", "0.5"});
  ASSERT_EQ(b.wait_exit(30s), 0) << b.output();
  std::ifstream in(png, std::ios::binary);
  std::array<unsigned char, 24> h{};
  in.read(reinterpret_cast<char*>(h.data()), h.size());
  // IHDR width and height (big-endian): the 1000 x 650 mm board at 0.5 px/mm.
  const unsigned width = (h[16] << 24) | (h[17] << 16) | (h[18] << 8) | h[19];
  const unsigned height = (h[20] << 24) | (h[21] << 16) | (h[22] << 8) | h[23];
  EXPECT_NEAR(width, 500, 2);
  EXPECT_NEAR(height, 325, 2);
}

}  // namespace
}  // namespace armlab::test

namespace armlab::test {
namespace {

// Six cubes of both sizes and all six paints, apart from one another and the tags, one small
// cube on a large one (blue on green: the green top is covered and not expected).
const char* kSixBlocks =
    "blocks:\n"
    "  - {id: 1, colour: red,    size: 0.025, x: -0.20, y: 0.15, yaw: 0.2}\n"
    "  - {id: 2, colour: green,  size: 0.038, x:  0.00, y: 0.30, yaw: -0.4}\n"
    "  - {id: 3, colour: blue,   size: 0.025, x:  0.00, y: 0.30, z: 0.038, yaw: 0.15}\n"
    "  - {id: 4, colour: yellow, size: 0.038, x:  0.22, y: 0.15, yaw: 0.6}\n"
    "  - {id: 5, colour: orange, size: 0.025, x:  0.15, y: 0.38, yaw: -0.7}\n"
    "  - {id: 6, colour: violet, size: 0.038, x: -0.12, y: 0.40, yaw: 0.05}\n";

constexpr double kPi = 3.14159265358979323846;

double fold_quarter(double a) {  // a cube's yaw is defined modulo a quarter turn
  a = std::fmod(a + kPi / 4, kPi / 2);
  if (a < 0) a += kPi / 2;
  return a - kPi / 4;
}

// The JSON document a command printed (one line).
nlohmann::json json_output(const std::string& out) {
  const auto brace = out.find('{');
  if (brace == std::string::npos) throw std::runtime_error("no JSON in: " + out);
  return nlohmann::json::parse(out.substr(brace));
}

std::pair<unsigned, unsigned> png_size(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<unsigned char, 24> h{};
  in.read(reinterpret_cast<char*>(h.data()), h.size());
  if (!in) return {0, 0};
  return {(h[16] << 24) | (h[17] << 16) | (h[18] << 8) | h[19],
          (h[20] << 24) | (h[21] << 16) | (h[22] << 8) | h[23]};
}

Eigen::Vector3d xyz(const nlohmann::json& v) {
  return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
}
Eigen::Vector3d xyz_of_detection(const nlohmann::json& d) {
  return {d["x"].get<double>(), d["y"].get<double>(), d["z"].get<double>()};
}

struct Errors {
  double centre_mm = 0, yaw_deg = 0;
};

// Every block of a recorded frame's truth visible from above (not held, nothing on it) found
// once, nearest in x, y within 10 mm, with its colour, size class and level, top centre within
// 3 mm and yaw within 3 degrees; no other detection but flagged distractors.
Errors expect_truth_found(const nlohmann::json& detections, const nlohmann::json& truth,
                          const std::string& where) {
  Errors worst;
  std::set<int> supports;
  for (const auto& b : truth)
    if (b["support"].get<int>() >= 0) supports.insert(b["support"].get<int>());
  std::vector<int> used(detections.size(), 0);
  for (const auto& b : truth) {
    if (b["held"].get<bool>() || b["off_board"].get<bool>()) continue;
    const int id = b["id"].get<int>();
    if (supports.count(id) != 0) continue;
    const Eigen::Vector3d top = xyz(b["top_centre"]);
    int best = -1;
    double best_d = 1e9;
    for (std::size_t i = 0; i < detections.size(); ++i) {
      const double d = (xyz_of_detection(detections[i]) - top).head<2>().norm();
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(i);
      }
    }
    const std::string what =
        where + ": block " + std::to_string(id) + " (" + b["colour"].get<std::string>() + ") at " +
        std::to_string(top.x() * 1e3) + ", " + std::to_string(top.y() * 1e3) + " mm";
    if (best < 0 || best_d > 0.010) {
      ADD_FAILURE() << what << " not found (nearest detection " << best_d * 1e3 << " mm off)";
      continue;
    }
    const nlohmann::json& d = detections[static_cast<std::size_t>(best)];
    ++used[static_cast<std::size_t>(best)];
    const double err_mm = (xyz_of_detection(d) - top).norm() * 1e3;
    const double yaw_err =
        std::abs(fold_quarter(d["yaw"].get<double>() - b["yaw"].get<double>())) * 180 / kPi;
    worst.centre_mm = std::max(worst.centre_mm, err_mm);
    worst.yaw_deg = std::max(worst.yaw_deg, yaw_err);
    EXPECT_EQ(d["colour"], b["colour"]) << what;
    EXPECT_EQ(d["size"], b["size"].get<double>() > 0.03 ? "large" : "small")
        << what << ": edge " << d["edge_mm"] << " mm";
    EXPECT_EQ(d["level"], b["level"]) << what << ": top at " << d["z"].get<double>() * 1e3 << " mm";
    EXPECT_FALSE(d["distractor"].get<bool>()) << what;
    EXPECT_LT(err_mm, 3.0) << what << ": detected at " << xyz_of_detection(d).transpose() * 1e3
                           << " mm";
    EXPECT_LT(yaw_err, 3.0) << what << ": yaw " << d["yaw"].get<double>() * 180 / kPi
                            << " deg, truth " << b["yaw"].get<double>() * 180 / kPi << " deg";
  }
  for (std::size_t i = 0; i < detections.size(); ++i) {
    EXPECT_LE(used[i], 1) << where << ": detection " << i << " matched " << used[i] << " blocks";
    if (used[i] == 0) {
      EXPECT_TRUE(detections[i]["distractor"].get<bool>())
          << where << ": false detection " << detections[i].dump();
    }
  }
  return worst;
}

// Two detection lists of one static scene from frames that differ only by the sensor's
// noise: the same blocks, centres within `centre_mm`, yaws within `yaw_deg`.
Errors expect_same_detections(const nlohmann::json& a, const nlohmann::json& b, double centre_mm,
                              double yaw_deg, const std::string& where) {
  Errors worst;
  EXPECT_EQ(a.size(), b.size()) << where << ":\n" << a.dump() << "\n" << b.dump();
  for (const auto& da : a) {
    const nlohmann::json* best = nullptr;
    double best_d = 1e9;
    for (const auto& db : b) {
      const double d = (xyz_of_detection(da) - xyz_of_detection(db)).norm();
      if (d < best_d) {
        best_d = d;
        best = &db;
      }
    }
    if (best == nullptr) {
      ADD_FAILURE() << where << ": no counterpart for " << da.dump();
      continue;
    }
    const double yaw_err =
        std::abs(fold_quarter(da["yaw"].get<double>() - (*best)["yaw"].get<double>())) * 180 / kPi;
    worst.centre_mm = std::max(worst.centre_mm, best_d * 1e3);
    worst.yaw_deg = std::max(worst.yaw_deg, yaw_err);
    EXPECT_EQ(da["colour"], (*best)["colour"]) << where << ": " << da.dump();
    EXPECT_EQ(da["size"], (*best)["size"]) << where << ": " << da.dump();
    EXPECT_EQ(da["level"], (*best)["level"]) << where << ": " << da.dump();
    EXPECT_EQ(da["distractor"], (*best)["distractor"]) << where << ": " << da.dump();
    EXPECT_LT(best_d * 1e3, centre_mm) << where << ": " << da.dump() << " vs " << best->dump();
    EXPECT_LT(yaw_err, yaw_deg) << where << ": " << da.dump() << " vs " << best->dump();
  }
  return worst;
}

TEST(TwinCamera, DetectOnTheLiveCameraAndOnItsRecordingFindsTheBlocks) {
  const auto t0 = std::chrono::steady_clock::now();
  // Given the twin with six cubes (one stacked), streaming at 4 fps and recording every frame
  TempDir dir;
  const std::string scene = dir.path() + "/scene.yaml";
  std::ofstream(scene) << kSixBlocks;
  const std::string record = dir.path() + "/frames";
  HilProcess hil({"--scene", scene, "--camera", "127.0.0.1:0", "--fps", "4", "--record", record,
                  "--record-every", "1"});
  const auto line = hil.process->wait_for_line("armlab-hil: camera ", 10s);
  ASSERT_TRUE(line) << hil.process->output();
  const std::string camera = line->substr(line->rfind(' ') + 1);
  // and the camera calibrated from the live stream
  const std::string cal = dir.path() + "/calibration.yaml";
  ChildProcess c(ARMLAB_HOST_EXE, {"--json", "calibrate", "--camera", camera, "--out", cal});
  ASSERT_EQ(c.wait_exit(30s), 0) << c.output();

  // When the blocks are detected on the live stream, the frame annotated
  const std::string png = dir.path() + "/detected.png";
  ChildProcess live(ARMLAB_HOST_EXE, {"detect", "--camera", camera, "--calibration", cal, "--json",
                                      "--annotate", png});
  ASSERT_EQ(live.wait_exit(30s), 0) << live.output();
  const nlohmann::json got = json_output(live.output());
  const std::uint64_t k = got["frame"].get<std::uint64_t>();
  // The stream's frame index is the recording's: stopping the twin finishes frame k's files.
  hil.process->stop();
  const std::string truth_path = record + "/" + hil::frame_basename(k) + ".json";
  ASSERT_TRUE(std::filesystem::exists(truth_path)) << truth_path << "\n" << hil.process->output();
  std::ifstream truth_in(truth_path);
  const nlohmann::json truth = nlohmann::json::parse(truth_in);

  // Then every block the camera can see is found where the twin has it
  const Errors live_err =
      expect_truth_found(got["blocks"], truth["blocks"], "live frame " + std::to_string(k));
  EXPECT_TRUE(got["arm_mask"].is_null()) << got["arm_mask"].dump();
  EXPECT_EQ(got["tags"].size(), 4U) << got["tags"].dump();
  EXPECT_LT(got["tag_rms_px"].get<double>(), 0.5);
  // and the annotated frame has the camera's size
  const hil::CameraConfig cc = hil::load_camera_config(hil::default_camera_config_path());
  EXPECT_EQ(png_size(png),
            (std::pair<unsigned, unsigned>(static_cast<unsigned>(cc.intrinsics.width),
                                           static_cast<unsigned>(cc.intrinsics.height))));

  // When the same frame is detected from the recording
  ChildProcess same(ARMLAB_HOST_EXE, {"detect", "--folder", record, "--frame", std::to_string(k),
                                      "--calibration", cal, "--json"});
  ASSERT_EQ(same.wait_exit(30s), 0) << same.output();
  const nlohmann::json rec = json_output(same.output());
  // Then it gives the same detections to the bit (lossless PNGs), with the arm masked at
  // the angles recorded with the frame: the sleep pose the twin starts in
  EXPECT_EQ(rec["frame"].get<std::uint64_t>(), k);
  EXPECT_EQ(rec["blocks"], got["blocks"]) << "recorded:\n"
                                          << rec["blocks"].dump() << "\nlive:\n"
                                          << got["blocks"].dump();
  ASSERT_TRUE(rec["arm_mask"].is_object()) << rec.dump();
  EXPECT_EQ(rec["arm_mask"]["source"], "recording");
  const ArmConfig config = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  ASSERT_EQ(truth["joints"].size(), 5U) << truth_path;
  ASSERT_EQ(rec["arm_mask"]["joints"].size(), 5U);
  for (std::size_t j = 0; j < 5; ++j) {
    EXPECT_DOUBLE_EQ(rec["arm_mask"]["joints"][j].get<double>(), truth["joints"][j].get<double>());
    EXPECT_NEAR(truth["joints"][j].get<double>(), config.sleep[j], 1e-3)
        << config.joints[j].name << " recorded with frame " << k;
  }
  ASSERT_TRUE(truth.contains("gripper")) << truth_path;
  EXPECT_NEAR(rec["arm_mask"]["finger_offset_m"].get<double>(),
              truth["finger_offset"].get<double>(), 1e-9);

  // When the frame before it, which differs only by its noise, is detected from the recording
  const std::uint64_t other = k - 1;
  ChildProcess prev(ARMLAB_HOST_EXE, {"detect", "--folder", record, "--frame",
                                      std::to_string(other), "--calibration", cal, "--json"});
  ASSERT_EQ(prev.wait_exit(30s), 0) << prev.output();
  const nlohmann::json before = json_output(prev.output());
  // Then the blocks agree within half a millimetre and 1.5 degrees (a 25 mm cube's yaw varies
  // with the noise by about 0.3 degrees RMS from frame to frame)
  const Errors noise =
      expect_same_detections(got["blocks"], before["blocks"], 0.5, 1.5,
                             "frames " + std::to_string(k) + " and " + std::to_string(other));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "[ detect ] live frame %llu vs truth: worst top centre %.2f mm, yaw %.2f deg; frames %llu "
      "and %llu: %.3f mm, %.3f deg; %.1f s\n",
      static_cast<unsigned long long>(k), live_err.centre_mm, live_err.yaw_deg,
      static_cast<unsigned long long>(k), static_cast<unsigned long long>(other), noise.centre_mm,
      noise.yaw_deg, seconds);
}

// The twin with the six cubes and its camera, and armlab-controller on its bus.
class TwinCameraArm : public ControllerTest {
 protected:
  void SetUp() override {
    std::ofstream(scene_) << kSixBlocks;
    start({"--scene", scene_, "--camera", "127.0.0.1:0", "--fps", "4"});
  }
  TempDir dir_;
  std::string scene_ = dir_.path() + "/scene.yaml";
};

TEST_F(TwinCameraArm, DetectMasksTheArmAtTheAnglesTheControllerStreams) {
  // Given the twin's camera calibrated, and the arm resting in its sleep pose under
  // armlab-controller
  const auto line = hil_->process->wait_for_line("armlab-hil: camera ", 10s);
  ASSERT_TRUE(line) << hil_->process->output();
  const std::string camera = line->substr(line->rfind(' ') + 1);
  const std::string cal = dir_.path() + "/calibration.yaml";
  ChildProcess c(ARMLAB_HOST_EXE, {"calibrate", "--camera", camera, "--out", cal});
  ASSERT_EQ(c.wait_exit(30s), 0) << c.output();
  // When the blocks are detected with the arm's angles from the controller
  const std::string controller = "127.0.0.1:" + std::to_string(port_);
  ChildProcess d(ARMLAB_HOST_EXE,
                 {"--config", std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml", "detect",
                  "--camera", camera, "--calibration", cal, "--controller", controller, "--json"});
  ASSERT_EQ(d.wait_exit(30s), 0) << d.output();
  const nlohmann::json got = json_output(d.output());
  // Then the mask is at the arm's true joint angles (to an encoder count) and finger offset
  const std::vector<double> q = truth();
  const nlohmann::json& arm = got["arm_mask"];
  ASSERT_TRUE(arm.is_object()) << got.dump();
  EXPECT_EQ(arm["source"], "controller " + controller);
  ASSERT_EQ(arm["joints"].size(), 5U);
  for (std::size_t j = 0; j < 5; ++j)
    EXPECT_NEAR(arm["joints"][j].get<double>(), q[j], 0.003) << config_.joints[j].name;
  ASSERT_TRUE(arm.contains("gripper")) << arm.dump();
  EXPECT_NEAR(arm["gripper"].get<double>(), q[5], 0.003);
  EXPECT_NEAR(arm["finger_offset_m"].get<double>(),
              config_.finger_offset(arm["gripper"].get<double>()), 1e-12);
  // and the blocks, away from the arm, are found as the twin has them
  nlohmann::json truth_blocks = nlohmann::json::array();
  const hil::v1::WorldState world = hil_control_->world();
  for (const auto& b : world.blocks()) {
    truth_blocks.push_back({{"id", b.id()},
                            {"colour", b.colour()},
                            {"size", b.size()},
                            {"top_centre", {b.x(), b.y(), b.z() + b.size() / 2}},
                            {"yaw", b.yaw()},
                            {"level", b.level()},
                            {"held", b.held()},
                            {"off_board", b.off_board()},
                            {"support", b.support()}});
  }
  const Errors e = expect_truth_found(got["blocks"], truth_blocks, "masked frame");
  std::printf("[ detect ] arm masked from the controller: worst top centre %.2f mm, yaw %.2f deg\n",
              e.centre_mm, e.yaw_deg);
}

// armlab-host with its standard error merged into the output, and its exit status.
std::pair<int, std::string> run_host_merged(const std::vector<std::string>& args) {
  std::vector<std::string> a{"-c", "exec \"$0\" \"$@\" 2>&1", ARMLAB_HOST_EXE};
  a.insert(a.end(), args.begin(), args.end());
  ChildProcess p("/bin/sh", a);
  const auto rc = p.wait_exit(30s);
  return {rc ? *rc : -1, p.output()};
}

TEST(TwinCamera, DetectRefusesAMissingOrMismatchedInputByName) {
  // Given a recorded 1280x720 frame (a checkerboard view) and a calibration for 640x480 images
  TempDir dir;
  const std::string folder = dir.path() + "/views";
  ChildProcess r(ARMLAB_HIL_EXE, {"--render-checkerboards", folder, "--count", "1"});
  ASSERT_EQ(r.wait_exit(30s), 0) << r.output();
  const std::string cal = dir.path() + "/calibration.yaml";
  std::ofstream(cal)
      << "calibration:\n"
         "  intrinsics: {width: 640, height: 480, fx: 450, fy: 450, cx: 319.5, "
         "cy: 239.5, distortion: [0, 0, 0, 0, 0]}\n"
         "  world_from_camera: [1, 0, 0, 0, 0, -1, 0, 0.2, 0, 0, -1, 1, 0, 0, 0, 1]\n"
         "  reprojection_rms_px: 0.1\n"
         "  tags_used: [1, 2, 3, 4]\n";
  const std::string nowhere = dir.path() + "/none.yaml";
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases{
      {{"detect", "--calibration", cal}, "detect: give a frame source: --camera HOST:PORT"},
      {{"detect", "--camera", "127.0.0.1:9", "--folder", folder, "--calibration", cal},
       "not both (--camera 127.0.0.1:9, --folder " + folder + ")"},
      {{"detect", "--folder", folder}, "detect: give --calibration FILE"},
      {{"detect", "--folder", folder, "--calibration", nowhere}, "cannot read " + nowhere},
      {{"detect", "--folder", folder, "--calibration", cal},
       "calibration " + cal + " is for 640x480 images, frame 0 is 1280x720"},
      {{"detect", "--folder", folder, "--frame", "5", "--calibration", cal},
       "no frame 5 (frame_000005.json; 1 frames listed, indices 0..0)"},
      {{"detect", "--camera", "127.0.0.1:9", "--frame", "5", "--calibration", cal},
       "--frame 5 picks a recorded frame: use it with --folder"},
      {{"detect", "--folder", folder, "--controller", "127.0.0.1:47600", "--calibration", cal},
       "with --folder the angles recorded with the frame are used"},
  };
  for (const Case& c : cases) {
    // When detect runs with it, then it exits 1 and says which value breaks which rule
    const auto [rc, out] = run_host_merged(c.args);
    std::string line;
    for (const auto& a : c.args) line += " " + a;
    EXPECT_EQ(rc, 1) << "armlab-host" << line << "\n" << out;
    EXPECT_NE(out.find(c.message), std::string::npos)
        << "armlab-host" << line << "\nexpected: " << c.message << "\ngot: " << out;
  }
}

}  // namespace
}  // namespace armlab::test
