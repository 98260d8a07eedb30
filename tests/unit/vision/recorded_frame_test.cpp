// A recorded frame's JSON and a streamed camera frame, read from text and bytes
// (host/vision/src/frame_source.cpp; the JSON through recording::parse_frame_json of
// armlab/common/recording.hpp): numbers a frame cannot hold are refused naming the file and
// the field, never cast. The inputs are the fuzz targets' findings (tests/fuzz/corpus/).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "armlab/common/error.hpp"
#include "armlab/host/vision/frame_source.hpp"
#include "camera.pb.h"

namespace armlab::host::vision {
namespace {

std::string json_with(const std::string& width, const std::string& rest = "") {
  return R"({"intrinsics": {"width": )" + width +
         R"(, "height": 3, "fx": 1, "fy": 1, "cx": 2, "cy": 1.5})" + rest + "}";
}

// The refusal's text, or "" when it parsed.
std::string refusal(const std::string& json) {
  try {
    (void)parse_recorded_frame(json, "frame_000007.json", 7);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(RecordedFrame, ASizeThatIsNoWholePixelCountIsRefusedNamingTheField) {
  // Given widths a frame cannot have: far beyond int (once cast, undefined), a fraction,
  // negative, zero, and one past the limit
  for (const std::string w : {"1e300", "4.5", "-4", "0", "16385", "18446744073709551615"}) {
    // When the JSON is read, then it is refused naming the file, the field and the value
    const std::string why = refusal(json_with(w));
    EXPECT_NE(why.find("frame_000007.json: intrinsics.width: "), std::string::npos)
        << w << ": " << why;
  }
  // And a good one reads
  EXPECT_EQ(refusal(json_with("4")), "");
  EXPECT_EQ(parse_recorded_frame(json_with("4"), "f.json", 7).intrinsics.width, 4);
}

TEST(RecordedFrame, AnIndexOrFocalLengthOutOfRangeIsRefused) {
  EXPECT_NE(refusal(json_with("4", R"(, "index": -1)")).find("index: -1 is not a frame number"),
            std::string::npos)
      << refusal(json_with("4", R"(, "index": -1)"));
  EXPECT_NE(refusal(json_with("4", R"(, "index": 2.5)")).find("index"), std::string::npos);
  const std::string no_focal =
      R"({"intrinsics": {"width": 4, "height": 3, "fx": 0, "fy": 1, "cx": 2, "cy": 1.5}})";
  EXPECT_NE(refusal(no_focal).find("intrinsics.fx: 0 is not a focal length"), std::string::npos)
      << refusal(no_focal);
  EXPECT_EQ(parse_recorded_frame(json_with("4", R"(, "index": 12)"), "f.json", 7).index, 12U);
}

TEST(CameraFrameMessage, IntrinsicsThatAreNoCameraMakeTheFrameMalformed) {
  // Given a frame whose sizes agree but whose focal length is not a number
  camera::v1::CameraFrame f;
  f.mutable_intrinsics()->set_width(2);
  f.mutable_intrinsics()->set_height(1);
  f.mutable_intrinsics()->set_fx(std::nan(""));
  f.mutable_intrinsics()->set_fy(1);
  f.mutable_intrinsics()->set_cx(1);
  f.mutable_intrinsics()->set_cy(0.5);
  f.set_colour_bgr(std::string(6, '\x10'));
  f.set_depth_mm(std::string(4, '\x01'));
  FrameData out;
  // Then it is not decoded; with a focal length it is
  EXPECT_FALSE(decode_camera_frame(f.SerializeAsString(), out));
  f.mutable_intrinsics()->set_fx(1);
  ASSERT_TRUE(decode_camera_frame(f.SerializeAsString(), out));
  EXPECT_EQ(out.colour.cols, 2);
  EXPECT_EQ(out.depth.at<std::uint16_t>(0, 1), 0x0101);
}

}  // namespace
}  // namespace armlab::host::vision
