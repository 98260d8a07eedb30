// The camera client's message handling (TwinFrameSource, host/vision/src/frame_source.cpp):
// a stream framed as the client reads it, each frame decoded as a CameraFrame. A frame that
// decodes has images of the size its intrinsics give.
#include <fuzzer/FuzzedDataProvider.h>

#include "armlab/common/framing.hpp"
#include "armlab/host/vision/frame_source.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  armlab::fuzz::quiet_protobuf();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  armlab::FrameDecoder decoder(64U << 20);  // the client's cap
  decoder.feed(std::string_view(reinterpret_cast<const char*>(data), size));
  for (int frames = 0; frames < 16; ++frames) {
    std::string_view payload;
    if (decoder.next(payload) != armlab::FrameDecoder::Status::kFrame) break;
    armlab::host::vision::FrameData f;
    if (!armlab::host::vision::decode_camera_frame(payload, f)) continue;
    const auto& k = f.intrinsics;
    ARMLAB_FUZZ_CHECK(f.colour.cols == k.width && f.colour.rows == k.height &&
                          f.colour.type() == CV_8UC3 && f.depth.size() == f.colour.size() &&
                          f.depth.type() == CV_16UC1,
                      "%dx%d colour, %dx%d depth for %dx%d intrinsics", f.colour.cols,
                      f.colour.rows, f.depth.cols, f.depth.rows, k.width, k.height);
  }
  return 0;
}
