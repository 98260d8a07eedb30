// A blocking client of armlab-hil's control interface (armlab.hil.v1 over TCP): ground
// truth, back-driving joints, fault injection. Used by the host's tools and by tests that
// score against the emulator.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

namespace armlab::hil::v1 {
class BusState;
class HilRequest;
class HilResponse;
class WorldState;
}  // namespace armlab::hil::v1

namespace armlab::host {

struct HilFaults {
  std::uint64_t seed = 1;
  double drop_status_fraction = 0;          // [0..1]
  double corrupt_byte_fraction = 0;         // [0..1] of status bytes
  double corrupt_instruction_fraction = 0;  // [0..1] of instruction bytes
  std::uint32_t extra_delay_us = 0;         // [us]
  std::uint32_t delay_jitter_us = 0;        // [us]
};

class HilClient {
 public:
  // Connects to host:port; throws IoError.
  HilClient(const std::string& host, std::uint16_t port,
            std::chrono::milliseconds timeout = std::chrono::milliseconds(2000));
  ~HilClient();
  HilClient(const HilClient&) = delete;
  HilClient& operator=(const HilClient&) = delete;

  // Each call throws armlab::Error carrying the emulator's message when refused.
  [[nodiscard]] armlab::hil::v1::BusState state();
  void back_drive(const std::string& joint, double position, double max_velocity);
  void set_faults(const HilFaults& faults);
  void clear_faults();
  void set_silent(std::uint8_t id, bool silent);
  void inject_hardware_error(std::uint8_t id, std::uint8_t bits);

  // The workspace twin: its ground truth (blocks, events, tool), a scene from a scene
  // file's text or seeded at random, and the camera's lighting (0 keeps a field).
  [[nodiscard]] armlab::hil::v1::WorldState world();
  void load_scene_yaml(const std::string& yaml);
  struct RandomScene {
    std::uint64_t seed = 1;
    std::uint32_t blocks = 8;
    std::uint32_t max_stack = 1;
    std::uint32_t distractors = 0;
  };
  void load_random_scene(const RandomScene& scene);
  // A contest's seeded starting board (pick-n-sort, pick-n-stack, line-em-up,
  // stack-em-high, to-the-sky; docs/contests.md); `blocks` is to-the-sky's cube count (0:
  // its default). Returns the truth just after the load.
  armlab::hil::v1::WorldState load_contest_scene(const std::string& contest, int level,
                                                 std::uint64_t seed, std::uint32_t blocks = 0);
  void set_lighting(double brightness, double colour_temperature);

  // Sends raw bytes as one frame and returns whether the emulator answered with an error
  // (for tests of malformed requests).
  [[nodiscard]] std::string send_raw_frame(const std::string& payload);

 private:
  armlab::hil::v1::HilResponse call(armlab::hil::v1::HilRequest& request);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::host
