// The recorder's JSON (hil/src/recorder.cpp through armlab/common/recording.hpp): the bytes
// a frame's truth is written as are the bytes armlab-hil has always written (the golden text
// below was written by the recorder before the format moved to common/), and every field the
// recorder writes reads back.
#include "armlab/hil/recorder.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

namespace armlab::hil {
namespace {

CameraConfig small_camera() {
  CameraConfig c;
  c.intrinsics.width = 64;
  c.intrinsics.height = 48;
  c.intrinsics.fx = 60.5;
  c.intrinsics.fy = 61.25;
  c.intrinsics.cx = 31.5;
  c.intrinsics.cy = 23.5;
  c.intrinsics.distortion = {0.1, -0.02, 0.001, -0.002, 0.003};
  c.world_from_camera = camera::look_at_pose({0.0, 0.15, 1.0}, {0.0, 0.15, 0.0}, 0.0);
  return c;
}

// Two blocks (one turned and held, one on the board under it), the arm, and a checkerboard.
FrameTruth rich_truth() {
  FrameTruth t;
  t.stamp = 1.25;
  BlockTruth a;
  a.block.id = 3;
  a.block.colour = Colour::kBlue;
  a.block.size = kLargeBlock;
  a.block.pose = upright_pose(0.1, 0.2, 0.019, 0.5);
  a.level = 0;
  BlockTruth b;
  b.block.id = 4;
  b.block.shape = Shape::kCylinder;
  b.block.colour = Colour::kViolet;
  b.block.pose = upright_pose(-0.05, 0.25, 0.3, -1.0);
  b.level = -1;
  b.held = true;
  b.off_board = false;
  b.support = 3;
  t.blocks = {a, b};
  t.events.grasps = 2;
  t.events.releases = 1;
  t.events.knocks = 5;
  t.tool = upright_pose(0.0, 0.3, 0.2, 0.25);
  t.finger_offset = 0.0185;
  t.joints = kin::JointAngles{0.1, -0.5, 0.6, 0.2, -0.3};
  t.gripper = 0.4;
  Checkerboard board;
  board.inner_cols = 3;
  board.inner_rows = 2;
  board.square = 0.02;
  board.margin = 0.01;
  board.thickness = 0.004;
  board.world_from_board = upright_pose(0.0, 0.15, 0.1, 0.0);
  t.checkerboard = board;
  return t;
}

std::string golden() {
  const std::string path =
      std::string(ARMLAB_SOURCE_DIR) + "/tests/unit/common/recording_golden.json";
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot read " << path;
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(Recorder, TheTruthJsonIsByteForByteTodaysFormat) {
  // Given a rich frame truth, when it is written as JSON
  const std::string got = truth_json(small_camera(), 42, rich_truth());
  // Then its bytes are those the recorder wrote before the format moved to common/
  const std::string want = golden();
  ASSERT_FALSE(want.empty());
  EXPECT_EQ(got, want);
}

TEST(Recorder, WhatItWritesReadsBackFieldByField) {
  // Given the record of a rich truth, written and read back
  const CameraConfig camera = small_camera();
  const FrameTruth truth = rich_truth();
  const recording::FrameRecord r =
      recording::parse_frame_json(truth_json(camera, 42, truth), "frame_000042.json", 0);
  // Then the camera, the blocks (top centre and yaw from each pose), the arm and the events
  // read as the truth had them
  EXPECT_EQ(r.index, 42U);
  EXPECT_EQ(r.intrinsics, camera.intrinsics);
  EXPECT_TRUE(r.world_from_camera.isApprox(camera.world_from_camera, 1e-15));
  ASSERT_TRUE(r.blocks.has_value());
  ASSERT_EQ(r.blocks->size(), 2U);
  const recording::BlockRecord& a = (*r.blocks)[0];
  EXPECT_EQ(a.id, 3);
  EXPECT_EQ(a.colour, Colour::kBlue);
  EXPECT_NEAR(a.top_centre.z(), 0.019 + kLargeBlock / 2, 1e-15) << a.top_centre.transpose();
  EXPECT_NEAR(a.yaw, 0.5, 1e-15);
  const recording::BlockRecord& b = (*r.blocks)[1];
  EXPECT_EQ(b.shape, Shape::kCylinder);
  EXPECT_TRUE(b.held);
  EXPECT_EQ(b.support, 3);
  EXPECT_EQ(b.level, -1);
  ASSERT_TRUE(r.joints.has_value());
  EXPECT_EQ(*r.joints, *truth.joints);
  EXPECT_EQ(r.gripper, truth.gripper);
  EXPECT_EQ(r.finger_offset, truth.finger_offset);
  EXPECT_EQ(r.events.knocks, 5U);
  // and the checkerboard's corners are where the camera sees them: all six in this view
  ASSERT_TRUE(r.checkerboard.has_value());
  EXPECT_EQ(r.checkerboard->corners_px.size(), 6U);
  const auto first = project_point(camera, truth.checkerboard->inner_corners().front());
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(r.checkerboard->corners_px.front(), *first);
}

}  // namespace
}  // namespace armlab::hil
