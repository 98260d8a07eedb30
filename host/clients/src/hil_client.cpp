#include "armlab/host/clients/hil_client.hpp"

#include "armlab/common/error.hpp"
#include "armlab/io/framed_client.hpp"
#include "hil.pb.h"

namespace armlab::host {

namespace pb = armlab::hil::v1;

struct HilClient::Impl {
  io::FramedClient client;
  std::chrono::milliseconds timeout;
  std::uint64_t sequence = 0;

  Impl(const std::string& host, std::uint16_t port, std::chrono::milliseconds t)
      : client("armlab-hil control", host, port, t), timeout(t) {}

  std::string exchange(const std::string& payload, const std::string& what) {
    client.send(payload);
    std::string_view reply;
    if (client.read_frame(reply, timeout) == io::FramedClient::Read::kTimeout) {
      throw IoError(client.where() + ": no answer to " + what + " within " +
                    std::to_string(timeout.count()) + " ms");
    }
    return std::string(reply);
  }
};

HilClient::HilClient(const std::string& host, std::uint16_t port, std::chrono::milliseconds timeout)
    : impl_(std::make_unique<Impl>(host, port, timeout)) {}

HilClient::~HilClient() = default;

pb::HilResponse HilClient::call(pb::HilRequest& request) {
  request.set_sequence(++impl_->sequence);
  const std::string reply = impl_->exchange(request.SerializeAsString(), request.GetTypeName());
  pb::HilResponse resp;
  if (!resp.ParseFromString(reply))
    throw ProtocolError(impl_->client.where() + ": reply does not parse");
  if (resp.sequence() != request.sequence()) {
    throw ProtocolError(impl_->client.where() + ": reply sequence " +
                        std::to_string(resp.sequence()) + " for request " +
                        std::to_string(request.sequence()));
  }
  if (!resp.ok()) throw Error("armlab-hil: " + resp.error());
  return resp;
}

pb::BusState HilClient::state() {
  pb::HilRequest r;
  r.mutable_get_state();
  return call(r).state();
}

pb::WorldState HilClient::world() {
  pb::HilRequest r;
  r.mutable_get_world();
  pb::HilResponse resp = call(r);
  if (!resp.has_world()) throw Error("armlab-hil: no workspace twin in this emulator");
  return resp.world();
}

void HilClient::load_scene_yaml(const std::string& yaml) {
  pb::HilRequest r;
  r.mutable_load_scene()->set_yaml(yaml);
  call(r);
}

void HilClient::load_random_scene(const RandomScene& scene) {
  pb::HilRequest r;
  pb::RandomScene* s = r.mutable_load_scene()->mutable_random();
  s->set_seed(scene.seed);
  s->set_blocks(scene.blocks);
  s->set_max_stack(scene.max_stack);
  s->set_distractors(scene.distractors);
  call(r);
}

pb::WorldState HilClient::load_contest_scene(const std::string& contest, int level,
                                             std::uint64_t seed, std::uint32_t blocks) {
  if (level < 1) {
    throw Error("load_contest_scene: contest " + contest + " has no level " +
                std::to_string(level) + " (levels start at 1)");
  }
  pb::HilRequest r;
  pb::ContestScene* c = r.mutable_load_scene()->mutable_contest();
  c->set_contest(contest);
  c->set_level(static_cast<std::uint32_t>(level));
  c->set_seed(seed);
  c->set_blocks(blocks);
  return call(r).world();
}

void HilClient::set_lighting(double brightness, double colour_temperature) {
  pb::HilRequest r;
  r.mutable_set_lighting()->set_brightness(brightness);
  r.mutable_set_lighting()->set_colour_temperature(colour_temperature);
  call(r);
}

void HilClient::back_drive(const std::string& joint, double position, double max_velocity) {
  pb::HilRequest r;
  r.mutable_back_drive()->set_joint(joint);
  r.mutable_back_drive()->set_position(position);
  r.mutable_back_drive()->set_max_velocity(max_velocity);
  call(r);
}

void HilClient::set_faults(const HilFaults& f) {
  pb::HilRequest r;
  pb::SetFaults* s = r.mutable_set_faults();
  s->set_seed(f.seed);
  s->set_drop_status_fraction(f.drop_status_fraction);
  s->set_corrupt_byte_fraction(f.corrupt_byte_fraction);
  s->set_corrupt_instruction_fraction(f.corrupt_instruction_fraction);
  s->set_extra_delay_us(f.extra_delay_us);
  s->set_delay_jitter_us(f.delay_jitter_us);
  call(r);
}

void HilClient::clear_faults() {
  pb::HilRequest r;
  r.mutable_clear_faults();
  call(r);
}

void HilClient::set_silent(std::uint8_t id, bool silent) {
  pb::HilRequest r;
  r.mutable_set_silent()->set_id(id);
  r.mutable_set_silent()->set_silent(silent);
  call(r);
}

void HilClient::inject_hardware_error(std::uint8_t id, std::uint8_t bits) {
  pb::HilRequest r;
  r.mutable_inject_hardware_error()->set_id(id);
  r.mutable_inject_hardware_error()->set_bits(bits);
  call(r);
}

std::string HilClient::send_raw_frame(const std::string& payload) {
  const std::string reply = impl_->exchange(payload, "raw frame");
  pb::HilResponse resp;
  if (!resp.ParseFromString(reply))
    throw ProtocolError(impl_->client.where() + ": reply does not parse");
  return resp.ok() ? std::string() : resp.error();
}

}  // namespace armlab::host
