// The one translation unit that talks to MuJoCo (mujoco.h).
#include "armlab/hil/physics/physics_world.hpp"

#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>

#include "armlab/common/error.hpp"
#include "armlab/hil/physics/mjcf.hpp"

namespace armlab::hil::physics {

namespace {

constexpr const char* kModelFile = "armlab_twin.xml";

struct ModelDeleter {
  void operator()(mjModel* m) const noexcept { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const noexcept { mj_deleteData(d); }
};

// Compiles MJCF text through MuJoCo's in-memory file system (2.2 has no mjSpec).
mjModel* compile(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), kModelFile, static_cast<int>(xml.size())) != 0) {
    throw ConfigError("physics: MuJoCo's file system refused the generated model");
  }
  const int slot = mj_findFileVFS(vfs.get(), kModelFile);
  std::memcpy(vfs->filedata[slot], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(kModelFile, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (m == nullptr) throw ConfigError(std::string("physics: MuJoCo refused the model: ") + error);
  return m;
}

int find(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw ConfigError("physics: the generated model has no '" + name + "'");
  return id;
}

}  // namespace

struct PhysicsWorld::Impl {
  std::string xml;
  std::unique_ptr<mjModel, ModelDeleter> model;
  std::unique_ptr<mjData, DataDeleter> data;
  FingerPolynomial fingers;
  std::vector<int> joint_qpos, joint_dof;  // per ArmConfig joint
  std::array<int, 2> finger_qpos{}, finger_dof{}, pad_geom{-1, -1};
  std::vector<int> block_qpos;
  std::vector<Toucher> geom_toucher;  // per geom
  std::vector<Block> blocks;
  std::vector<double> torque;  // [N m] per joint
  double remainder = 0;        // [s] of a step() not yet simulated
  std::uint64_t overflows = 0;

  void index(const ArmConfig& config) {
    const mjModel* m = model.get();
    for (const JointConfig& j : config.joints) {
      const int id = find(m, mjOBJ_JOINT, j.name);
      joint_qpos.push_back(m->jnt_qposadr[id]);
      joint_dof.push_back(m->jnt_dofadr[id]);
    }
    const std::array<const char*, 2> finger_names{"left_finger", "right_finger"};
    for (std::size_t f = 0; f < 2; ++f) {
      const int id = find(m, mjOBJ_JOINT, finger_names[f]);
      finger_qpos[f] = m->jnt_qposadr[id];
      finger_dof[f] = m->jnt_dofadr[id];
      if (config.gripper.pad_thickness > 0) {
        pad_geom[f] = find(m, mjOBJ_GEOM, f == 0 ? "left_pad" : "right_pad");
      }
    }
    geom_toucher.assign(static_cast<std::size_t>(m->ngeom), {Toucher::Kind::kArm, -1});
    geom_toucher[static_cast<std::size_t>(find(m, mjOBJ_GEOM, "board"))] = {};
    geom_toucher[static_cast<std::size_t>(find(m, mjOBJ_GEOM, "floor"))] = {Toucher::Kind::kFloor,
                                                                            -1};
    for (std::size_t f = 0; f < 2; ++f) {
      if (pad_geom[f] < 0) continue;
      geom_toucher[static_cast<std::size_t>(pad_geom[f])] = {
          f == 0 ? Toucher::Kind::kLeftPad : Toucher::Kind::kRightPad, -1};
    }
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      const int body = find(m, mjOBJ_BODY, "block_" + std::to_string(b));
      block_qpos.push_back(m->jnt_qposadr[m->body_jntadr[body]]);
      for (int g = 0; g < m->ngeom; ++g) {
        if (m->geom_bodyid[g] == body) {
          geom_toucher[static_cast<std::size_t>(g)] = {Toucher::Kind::kBlock, static_cast<int>(b)};
        }
      }
    }
  }

  void set_horn(std::size_t gripper_joint, double angle) {
    data->qpos[joint_qpos[gripper_joint]] = angle;
    for (std::size_t f = 0; f < 2; ++f) data->qpos[finger_qpos[f]] = fingers(angle);
  }
};

PhysicsWorld::PhysicsWorld(const ArmConfig& config, const DynamicsConfig& dynamics,
                           const std::vector<Block>& blocks, const workspace::Board& board,
                           const std::vector<double>& start_angles)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.xml = generate_mjcf(config, dynamics, blocks, board);
  w.model.reset(compile(w.xml));
  w.data.reset(mj_makeData(w.model.get()));
  w.fingers = finger_polynomial(config);
  w.blocks = blocks;
  w.index(config);
  w.torque.assign(config.joints.size(), 0.0);
  for (std::size_t j = 0; j < config.joints.size(); ++j) {
    const double q = j < start_angles.size() ? start_angles[j] : 0.0;
    w.data->qpos[w.joint_qpos[j]] = q;
  }
  const int gripper = config.joint_index(config.gripper.joint);
  w.set_horn(static_cast<std::size_t>(gripper),
             w.data->qpos[w.joint_qpos[static_cast<std::size_t>(gripper)]]);
  mj_forward(w.model.get(), w.data.get());
}

PhysicsWorld::~PhysicsWorld() = default;
PhysicsWorld::PhysicsWorld(PhysicsWorld&&) noexcept = default;
PhysicsWorld& PhysicsWorld::operator=(PhysicsWorld&&) noexcept = default;

void PhysicsWorld::set_joint_torque(std::size_t joint, double torque) noexcept {
  if (joint < impl_->torque.size()) impl_->torque[joint] = torque;
}

void PhysicsWorld::add_joint_torque(std::size_t joint, double torque) noexcept {
  if (joint < impl_->torque.size()) impl_->torque[joint] += torque;
}

void PhysicsWorld::step(double dt) noexcept {
  Impl& w = *impl_;
  const double h = w.model->opt.timestep;
  w.remainder += dt;
  const auto steps = static_cast<long>(std::floor(w.remainder / h + 1e-9));
  w.remainder -= static_cast<double>(steps) * h;
  for (long s = 0; s < steps; ++s) {
    for (std::size_t j = 0; j < w.torque.size(); ++j) {
      w.data->qfrc_applied[w.joint_dof[j]] = w.torque[j];
    }
    const int full_before = w.data->warning[mjWARN_CONTACTFULL].number;
    mj_step(w.model.get(), w.data.get());
    if (w.data->warning[mjWARN_CONTACTFULL].number != full_before) ++w.overflows;
  }
}

double PhysicsWorld::time() const noexcept {
  return impl_->data->time;
}
double PhysicsWorld::timestep() const noexcept {
  return impl_->model->opt.timestep;
}
std::size_t PhysicsWorld::joint_count() const noexcept {
  return impl_->joint_qpos.size();
}

double PhysicsWorld::joint_position(std::size_t joint) const noexcept {
  return joint < joint_count() ? impl_->data->qpos[impl_->joint_qpos[joint]] : 0.0;
}

double PhysicsWorld::joint_velocity(std::size_t joint) const noexcept {
  return joint < joint_count() ? impl_->data->qvel[impl_->joint_dof[joint]] : 0.0;
}

double PhysicsWorld::finger_offset(Finger finger) const noexcept {
  return impl_->data->qpos[impl_->finger_qpos[finger == Finger::kLeft ? 0 : 1]];
}

std::size_t PhysicsWorld::block_count() const noexcept {
  return impl_->blocks.size();
}

Eigen::Isometry3d PhysicsWorld::block_pose(std::size_t block) const noexcept {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  if (block >= block_count()) return pose;
  const mjtNum* q = impl_->data->qpos + impl_->block_qpos[block];
  pose.translation() = Eigen::Vector3d{q[0], q[1], q[2]};
  pose.linear() = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
  return pose;
}

std::vector<Block> PhysicsWorld::blocks() const {
  std::vector<Block> out = impl_->blocks;
  for (std::size_t b = 0; b < out.size(); ++b) out[b].pose = block_pose(b);
  return out;
}

std::vector<ContactForce> PhysicsWorld::contacts() const {
  const Impl& w = *impl_;
  std::vector<ContactForce> out;
  out.reserve(static_cast<std::size_t>(w.data->ncon));
  for (int i = 0; i < w.data->ncon; ++i) {
    const mjContact& c = w.data->contact[i];
    mjtNum f[6];
    mj_contactForce(w.model.get(), w.data.get(), i, f);
    // The frame's rows: the normal (from geom1 toward geom2), then the two tangents.
    const Eigen::Vector3d n{c.frame[0], c.frame[1], c.frame[2]};
    const Eigen::Vector3d t1{c.frame[3], c.frame[4], c.frame[5]};
    const Eigen::Vector3d t2{c.frame[6], c.frame[7], c.frame[8]};
    ContactForce cf;
    cf.a = w.geom_toucher[static_cast<std::size_t>(c.geom1)];
    cf.b = w.geom_toucher[static_cast<std::size_t>(c.geom2)];
    cf.position = {c.pos[0], c.pos[1], c.pos[2]};
    cf.force = f[0] * n + f[1] * t1 + f[2] * t2;
    cf.normal = f[0];
    out.push_back(cf);
  }
  return out;
}

double PhysicsWorld::pad_force(Finger finger) const {
  const Toucher::Kind pad =
      finger == Finger::kLeft ? Toucher::Kind::kLeftPad : Toucher::Kind::kRightPad;
  double sum = 0;
  for (const ContactForce& c : contacts()) {
    const bool pad_block = (c.a.kind == pad && c.b.kind == Toucher::Kind::kBlock) ||
                           (c.b.kind == pad && c.a.kind == Toucher::Kind::kBlock);
    if (pad_block) sum += c.normal;
  }
  return sum;
}

void PhysicsWorld::set_block_pose(std::size_t block, const Eigen::Isometry3d& pose) noexcept {
  if (block >= block_count()) return;
  Impl& w = *impl_;
  mjtNum* q = w.data->qpos + w.block_qpos[block];
  const Eigen::Quaterniond r(pose.linear());
  const Eigen::Vector3d& t = pose.translation();
  q[0] = t.x(), q[1] = t.y(), q[2] = t.z(), q[3] = r.w(), q[4] = r.x(), q[5] = r.y(), q[6] = r.z();
  const int dof = w.model->jnt_dofadr[w.model->body_jntadr[mj_name2id(
      w.model.get(), mjOBJ_BODY, ("block_" + std::to_string(block)).c_str())]];
  for (int k = 0; k < 6; ++k) w.data->qvel[dof + k] = 0;
  mj_forward(w.model.get(), w.data.get());
}

void PhysicsWorld::set_joint_position(std::size_t joint, double angle) noexcept {
  if (joint >= joint_count()) return;
  Impl& w = *impl_;
  if (joint + 1 == joint_count()) {
    w.set_horn(joint, angle);  // the gripper: the fingers follow through the linkage
    for (std::size_t f = 0; f < 2; ++f) w.data->qvel[w.finger_dof[f]] = 0;
  } else {
    w.data->qpos[w.joint_qpos[joint]] = angle;
  }
  w.data->qvel[w.joint_dof[joint]] = 0;
  mj_forward(w.model.get(), w.data.get());
}

std::uint64_t PhysicsWorld::contact_overflows() const noexcept {
  return impl_->overflows;
}
const std::string& PhysicsWorld::mjcf() const noexcept {
  return impl_->xml;
}

}  // namespace armlab::hil::physics
