// The recorded folder's format (armlab/common/recording.hpp): the file names, the frame JSON
// written byte for byte as armlab-hil always has (recording_golden.json beside this file was
// written by the recorder before the format moved here), read back field by field, and
// refusals that name the file, the field, the value and the rule.
#include "armlab/common/recording.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "armlab/common/error.hpp"

namespace armlab::recording {
namespace {

namespace fs = std::filesystem;
using workspace::Colour;
using workspace::Shape;

std::string golden() {
  const fs::path path = fs::path(ARMLAB_SOURCE_DIR) / "tests/unit/common/recording_golden.json";
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot read " << path;
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The refusal's text, or "" when it parsed; any exception but ConfigError fails the test.
std::string refusal(const std::string& json) {
  try {
    (void)parse_frame_json(json, "DIR/frame_000007.json", 7);
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a ConfigError: " << e.what() << " for " << json;
  }
  return "";
}

const std::string kIntrinsics =
    R"("intrinsics": {"width": 4, "height": 3, "fx": 1, "fy": 1, "cx": 2, "cy": 1.5})";

// A frame with the given members after its intrinsics.
std::string frame_with(const std::string& rest) {
  return "{" + kIntrinsics + (rest.empty() ? "" : ", " + rest) + "}";
}

// One block with every field, `change` replacing or adding members as "key": value text.
std::string block_with(const std::string& change) {
  std::string b =
      R"({"id": 1, "colour": "red", "size": 0.025, "centre": [0, 0.2, 0.0125],)"
      R"( "top_centre": [0, 0.2, 0.025], "yaw": 0, "rotation": [1, 0, 0, 0, 1, 0, 0, 0, 1])";
  return frame_with(R"("blocks": [)" + b + (change.empty() ? "" : ", " + change) + "}]");
}

TEST(RecordingFiles, NamesPadTheIndexToSixDigits) {
  EXPECT_EQ(frame_basename(42), "frame_000042");
  EXPECT_EQ(frame_basename(1234567), "frame_1234567");
  const FrameFiles f = frame_files("DIR", 7);
  EXPECT_EQ(f.json, fs::path("DIR/frame_000007.json"));
  EXPECT_EQ(f.colour, fs::path("DIR/frame_000007_colour.png"));
  EXPECT_EQ(f.depth, fs::path("DIR/frame_000007_depth.png"));
}

TEST(RecordingFiles, AFrameIndexIsReadFromTheJsonNameOnly) {
  EXPECT_EQ(frame_index("frame_000042.json"), 42U);
  EXPECT_EQ(frame_index("frame_7.json"), 7U);
  EXPECT_EQ(frame_index("frame_18446744073709551615.json"), UINT64_MAX);
  for (const char* name :
       {"frame_.json", "frame_000042_colour.png", "frame_00a042.json", "frame_000042.json.bak",
        "frame_18446744073709551616.json", "frames_000042.json", "frame_-1.json", ""})
    EXPECT_FALSE(frame_index(name).has_value()) << name << " read as " << *frame_index(name);
}

class RecordingFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("armlab_recording_test_" +
            std::to_string(::testing::UnitTest::GetInstance()->current_test_info()->line()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void touch(const std::string& name) const { std::ofstream(dir_ / name) << "{}"; }
  fs::path dir_;
};

TEST_F(RecordingFolder, ListsTheFramesInIndexOrderAndIgnoresOtherFiles) {
  for (const char* name : {"frame_000010.json", "frame_000002.json", "frame_000002_colour.png",
                           "notes.json", "frame_x.json", "frame_99.json"})
    touch(name);
  EXPECT_EQ(list_frames(dir_), (std::vector<std::uint64_t>{2, 10, 99}));
}

TEST_F(RecordingFolder, AnEmptyOrMissingFolderIsRefusedByName) {
  try {
    (void)list_frames(dir_);
    ADD_FAILURE() << "an empty folder was listed";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "recorded folder " + dir_.string() + ": no frame_NNNNNN.json files");
  }
  try {
    (void)list_frames(dir_ / "nowhere");
    ADD_FAILURE() << "a missing folder was listed";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "recorded folder " + (dir_ / "nowhere").string() + ": not a directory");
  }
}

TEST_F(RecordingFolder, WritesAndReadsAFrameFileAndNamesOneItCannot) {
  // Given a record written to its file
  FrameRecord r;
  r.index = 3;
  r.intrinsics = camera::factory_intrinsics();
  r.blocks.emplace();
  const fs::path path = frame_files(dir_, 3).json;
  write_frame_json(path, r);
  // Then it reads back, and its bytes are to_json's
  EXPECT_EQ(read_frame_json(path, 0).intrinsics, r.intrinsics);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), to_json(r));
  // And a missing file, or one in a missing folder, is an IoError naming it
  EXPECT_THROW((void)read_frame_json(dir_ / "frame_000004.json", 4), IoError);
  try {
    write_frame_json(dir_ / "nowhere" / "frame_000001.json", r);
    ADD_FAILURE() << "wrote into a missing folder";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere/frame_000001.json"), std::string::npos)
        << e.what();
  }
}

TEST(RecordingJson, TheGoldenFrameReadsAndWritesBackByteForByte) {
  // Given the JSON the recorder wrote for a frame with blocks, the arm and a checkerboard
  const std::string want = golden();
  ASSERT_FALSE(want.empty());
  // When it is read and written again, then the bytes are the same
  const FrameRecord r = parse_frame_json(want, "recording_golden.json", 0);
  EXPECT_EQ(to_json(r), want);
  // and the fields are the recorder's
  EXPECT_EQ(r.index, 42U);
  EXPECT_DOUBLE_EQ(r.stamp, 1.25);
  EXPECT_EQ(r.intrinsics.width, 64);
  EXPECT_DOUBLE_EQ(r.intrinsics.distortion[4], 0.003);
  ASSERT_TRUE(r.blocks && r.blocks->size() == 2);
  EXPECT_EQ((*r.blocks)[0].colour, Colour::kBlue);
  EXPECT_EQ((*r.blocks)[1].shape, Shape::kCylinder);
  EXPECT_DOUBLE_EQ((*r.blocks)[1].top_centre.z(), 0.3125);
  EXPECT_EQ(r.events.grasps, 2U);
  ASSERT_TRUE(r.joints.has_value());
  EXPECT_DOUBLE_EQ((*r.joints)[4], -0.3);
  ASSERT_TRUE(r.checkerboard.has_value());
  EXPECT_EQ(r.checkerboard->inner_cols, 3);
  EXPECT_DOUBLE_EQ(r.checkerboard->world_from_board.translation().y(), 0.15);
}

TEST(RecordingJson, ARecordRoundTripsThroughItsText) {
  // Given a record with every field set
  FrameRecord r;
  r.index = 9;
  r.stamp = 0.5;
  r.intrinsics = camera::factory_intrinsics();
  r.intrinsics.distortion = {0.1, -0.2, 0.003, -0.004, 0.05};
  r.world_from_camera = camera::look_at_pose({0.1, 0.2, 1.0}, {0.0, 0.2, 0.0}, 0.3);
  BlockRecord b;
  b.id = 5;
  b.shape = Shape::kArch;
  b.colour = Colour::kOrange;
  b.size = 0.038;
  b.centre = {0.1, 0.2, 0.019};
  b.top_centre = {0.1, 0.2, 0.038};
  b.yaw = -0.25;
  b.rotation = Eigen::AngleAxisd(-0.25, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  b.level = 1;
  b.support = 2;
  r.blocks = std::vector<BlockRecord>{b};
  r.tool.translate(Eigen::Vector3d(0, 0.3, 0.2));
  r.finger_offset = 0.02;
  r.joints = kin::JointAngles{0.1, 0.2, 0.3, 0.4, 0.5};
  r.gripper = -0.1;
  r.events = {1, 2, 3, 4, 5, 6};
  CheckerboardRecord t;
  t.inner_cols = 9;
  t.inner_rows = 6;
  t.square = 0.025;
  t.corners_px = {{1.5, 2.5}, {3.25, 4.0}};
  r.checkerboard = t;
  // When it is written and read, then every field comes back exactly
  const FrameRecord back = parse_frame_json(to_json(r), "f.json", 0);
  EXPECT_EQ(back.index, 9U);
  EXPECT_EQ(back.intrinsics, r.intrinsics);
  EXPECT_TRUE(back.world_from_camera.matrix() == r.world_from_camera.matrix())
      << back.world_from_camera.matrix();
  ASSERT_TRUE(back.blocks && back.blocks->size() == 1);
  const BlockRecord& got = back.blocks->front();
  EXPECT_EQ(got.shape, Shape::kArch);
  EXPECT_EQ(got.colour, Colour::kOrange);
  EXPECT_TRUE(got.rotation == b.rotation) << got.rotation;
  EXPECT_EQ(got.level, 1);
  EXPECT_EQ(got.support, 2);
  EXPECT_FALSE(got.held);
  EXPECT_EQ(back.finger_offset, 0.02);
  EXPECT_EQ(back.gripper, -0.1);
  EXPECT_EQ(back.joints, r.joints);
  EXPECT_EQ(back.events.off_board, 6U);
  ASSERT_TRUE(back.checkerboard.has_value());
  EXPECT_EQ(back.checkerboard->corners_px, t.corners_px);
  EXPECT_EQ(to_json(back), to_json(r));
}

TEST(RecordingJson, OnlyTheIntrinsicsAreRequired) {
  // Given a frame with the camera alone, when it is read
  const FrameRecord r = parse_frame_json(frame_with(""), "f.json", 7);
  // Then the index is the file name's, and the truth is absent
  EXPECT_EQ(r.index, 7U);
  EXPECT_EQ(r.stamp, 0.0);
  EXPECT_FALSE(r.blocks.has_value());
  EXPECT_FALSE(r.joints.has_value());
  EXPECT_FALSE(r.gripper.has_value());
  EXPECT_FALSE(r.finger_offset.has_value());
  EXPECT_FALSE(r.checkerboard.has_value());
  // and a block's optional fields have their defaults
  const FrameRecord one = parse_frame_json(block_with(""), "f.json", 7);
  ASSERT_TRUE(one.blocks && one.blocks->size() == 1);
  EXPECT_EQ(one.blocks->front().shape, Shape::kCube);
  EXPECT_EQ(one.blocks->front().support, -1);
  EXPECT_EQ(one.blocks->front().level, 0);
}

TEST(RecordingJson, TextThatIsNoJsonObjectIsRefusedNamingTheFile) {
  for (const std::string text : {"", "{", "[1, 2", "{\"intrinsics\": }", "[]", "\"frame\"", "42",
                                 "{\"intrinsics\": {\"width\": 4,}}"}) {
    const std::string why = refusal(text);
    EXPECT_EQ(why.rfind("DIR/frame_000007.json: ", 0), 0U) << "'" << text << "': " << why;
  }
  EXPECT_NE(refusal("[]").find("the frame: [] is not a JSON object"), std::string::npos)
      << refusal("[]");
}

TEST(RecordingJson, AMissingFieldIsRefusedByItsPath) {
  const std::vector<std::pair<std::string, std::string>> cases{
      {"{}", "DIR/frame_000007.json: intrinsics: missing (required)"},
      {R"({"intrinsics": {"width": 4, "height": 3, "fy": 1, "cx": 2, "cy": 1.5}})",
       "DIR/frame_000007.json: intrinsics.fx: missing (required)"},
      {frame_with(R"("blocks": [{"id": 1}])"),
       "DIR/frame_000007.json: blocks[0].colour: missing (required)"},
      {frame_with(R"("checkerboard": {"inner_cols": 3})"),
       "DIR/frame_000007.json: checkerboard.inner_rows: missing (required)"},
  };
  for (const auto& [json, want] : cases) EXPECT_EQ(refusal(json), want) << json;
}

TEST(RecordingJson, AValueOfTheWrongTypeOrRangeIsRefusedNamingValueAndRule) {
  // Given fields that a frame cannot hold, then each refusal names the field, value and rule
  const std::vector<std::pair<std::string, std::string>> cases{
      {R"({"intrinsics": {"width": "4", "height": 3, "fx": 1, "fy": 1, "cx": 2, "cy": 1.5}})",
       "intrinsics.width: \"4\" is not a whole number in 1..16384"},
      {R"({"intrinsics": {"width": 4, "height": 3, "fx": "a", "fy": 1, "cx": 2, "cy": 1.5}})",
       "intrinsics.fx: \"a\" is not a finite number"},
      {frame_with(R"("index": -1)"), "index: -1 is not a frame number"},
      {frame_with(R"("stamp_s": -0.5)"), "stamp_s: -0.5 is not a time >= 0 [s]"},
      {frame_with(R"("depth_scale_m": 0.01)"),
       "depth_scale_m: 0.01 is not 0.001 (the depth PNGs hold millimetres)"},
      {frame_with(R"("joints": [0, 1, 2, 3])"), "joints: expected 5 angles [rad], got [0,1,2,3]"},
      {frame_with(R"("joints": [0, 1, 2, 3, "x"])"), "joints[4]: \"x\" is not a finite number"},
      {frame_with(R"("gripper": null)"), "gripper: null is not a finite number"},
      {frame_with(R"("finger_offset": -0.01)"), "finger_offset: -0.01 is not a distance >= 0 [m]"},
      {frame_with(R"("blocks": {})"), "blocks: {} is not an array of blocks"},
      {block_with(R"("colour": "pink")"),
       "blocks[0].colour: \"pink\" is not a block colour (red, orange, yellow, green, blue, "
       "violet)"},
      {block_with(R"("shape": "cone")"), "blocks[0].shape: \"cone\" is not a shape"},
      {block_with(R"("held": "yes")"), "blocks[0].held: \"yes\" is not true or false"},
      {block_with(R"("id": 1.5)"), "blocks[0].id: 1.5 is not a whole number in 0..2147483647"},
      {block_with(R"("level": -2)"), "blocks[0].level: -2 is not a whole number in -1.."},
      {block_with(R"("size": 0)"), "blocks[0].size: 0 is not a size > 0 [m]"},
      {block_with(R"("top_centre": [0, 1])"),
       "blocks[0].top_centre: [0,1] is not an array of 3 numbers"},
      {block_with(R"("rotation": [1, 0, 0, 0, 1, 0, 0, 0, 2])"),
       "blocks[0].rotation: is not a rotation"},
      {block_with(R"("rotation": [1, 0, 0, 0, 1, 0, 0, 0, -1])"),
       "blocks[0].rotation: is not a rotation"},
      {frame_with(R"("tool": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1])"),
       "tool: is not a rigid transform (its last row is not 0, 0, 0, 1)"},
      {frame_with(R"("events": {"grasps": -1})"),
       "events.grasps: -1 is not a count (a whole number >= 0)"},
      {frame_with(R"("checkerboard": {"inner_cols": 1})"),
       "checkerboard.inner_cols: 1 is not a whole number in 2..64"},
  };
  for (const auto& [json, want] : cases) {
    const std::string why = refusal(json);
    EXPECT_NE(why.find("DIR/frame_000007.json: " + want), std::string::npos)
        << json << "\n  refused as: " << why << "\n  expected:   " << want;
  }
}

TEST(RecordingJson, ALongValueIsQuotedShort) {
  // Given a width that is a long string, then the refusal quotes its start only
  const std::string why = refusal(R"({"intrinsics": {"width": ")" + std::string(500, 'w') + "\"}}");
  EXPECT_LT(why.size(), 160U) << why;
  EXPECT_NE(why.find("intrinsics.width: \"www"), std::string::npos) << why;
  EXPECT_NE(why.find("www... is not a whole number in 1..16384"), std::string::npos) << why;
}

}  // namespace
}  // namespace armlab::recording
