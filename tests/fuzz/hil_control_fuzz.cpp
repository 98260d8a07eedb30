// armlab-hil's control interface (hil/src/control_server.cpp): a byte stream framed as the
// server reads it, each frame handled by ControlServer::handle against an emulated bus with
// its workspace twin, the physics run between requests. Every request gets a response that
// parses, echoes its sequence and, when refused, says why; the joints and the blocks stay
// finite and the joints within their stops.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <memory>
#include <mutex>

#include "armlab/common/framing.hpp"
#include "armlab/common/workspace.hpp"
#include "armlab/hil/bus.hpp"
#include "armlab/hil/control_server.hpp"
#include "armlab/hil/scene_tracker.hpp"
#include "armlab/hil/world.hpp"
#include "fuzz_support.hpp"
#include "hil.pb.h"

namespace {

using namespace armlab;
namespace pb = armlab::hil::v1;

const workspace::Board& board() {
  static const workspace::Board b = workspace::load_board(workspace::default_board_path());
  return b;
}

struct Twin {
  hil::ServoBus bus{fuzz::arm(), hil::BusOptions{}};
  hil::World world{fuzz::arm(), board()};
  hil::SceneTracker tracker{world};
  std::mutex mutex;
  hil::TwinAccess access{&world, &tracker, {}};
  Twin() { bus.attach(&tracker); }
  ~Twin() { bus.attach(nullptr); }
};

void check(const Twin& twin, const pb::HilRequest* request, const std::string& response,
           bool malformed) {
  pb::HilResponse r;
  ARMLAB_FUZZ_CHECK(r.ParseFromString(response), "%zu-byte response does not parse: %s",
                    response.size(), fuzz::escaped(response).c_str());
  ARMLAB_FUZZ_CHECK(malformed == (request == nullptr), "malformed %d", malformed ? 1 : 0);
  ARMLAB_FUZZ_CHECK(r.ok() || !r.error().empty(), "refused without a reason");
  if (request != nullptr)
    ARMLAB_FUZZ_CHECK(r.sequence() == request->sequence(), "sequence %llu for %llu",
                      static_cast<unsigned long long>(r.sequence()),
                      static_cast<unsigned long long>(request->sequence()));
  for (const hil::JointState& j : twin.bus.joints()) {
    ARMLAB_FUZZ_CHECK(std::isfinite(j.position) && j.position >= j.config->lower - 1e-9 &&
                          j.position <= j.config->upper + 1e-9,
                      "%s at %g rad", j.config->name.c_str(), j.position);
  }
  for (const hil::Block& b : twin.world.blocks()) {
    ARMLAB_FUZZ_CHECK(b.pose.matrix().allFinite(), "block %d pose not finite", b.id);
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  armlab::fuzz::quiet_protobuf();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const double step =
      static_cast<double>(in.ConsumeIntegralInRange(0, 100)) * 1e-3;  // [s] of physics per request
  const std::string stream = in.ConsumeRemainingBytesAsString();
  auto twin = std::make_unique<Twin>();
  FrameDecoder decoder(1U << 20);  // the server's cap
  decoder.feed(std::string_view(stream));
  for (int frames = 0; frames < 32; ++frames) {
    std::string_view payload;
    if (decoder.next(payload) != FrameDecoder::Status::kFrame) break;
    pb::HilRequest request;
    const bool parses = request.ParseFromArray(payload.data(), static_cast<int>(payload.size()));
    bool malformed = false;
    const std::string response =
        hil::ControlServer::handle(twin->bus, twin->mutex, payload, malformed, twin->access);
    check(*twin, parses ? &request : nullptr, response, malformed);
    twin->bus.advance(twin->bus.time() + step);
  }
  return 0;
}
