#include "score_pieces.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "hil.pb.h"

namespace armlab::host::task::scoring {

bool Piece::upright(double tolerance) const noexcept {
  return rotation(2, 2) >= std::cos(tolerance);
}

bool Piece::covers(const Eigen::Vector2d& xy) const noexcept {
  const Eigen::Vector3d p =
      rotation.transpose() * Eigen::Vector3d(xy.x() - centre.x(), xy.y() - centre.y(), 0.0);
  const Eigen::Vector3d h = workspace::half_extents(shape, size);
  return std::abs(p.x()) <= h.x() && std::abs(p.y()) <= h.y() && std::abs(p.z()) <= h.z();
}

namespace {

Eigen::Matrix3d rotation_of(const armlab::hil::v1::BlockState& b) {
  if (b.rotation_size() != 9)
    return Eigen::AngleAxisd(b.yaw(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) r(i, k) = b.rotation(3 * i + k);
  }
  return r;
}

}  // namespace

std::vector<Piece> pieces_of(const armlab::hil::v1::WorldState& truth,
                             std::vector<std::string>& notes) {
  std::vector<Piece> out;
  for (const auto& b : truth.blocks()) {
    const auto shape = workspace::shape_from_string(b.shape().empty() ? "cube" : b.shape());
    const auto colour = workspace::colour_from_string(b.colour());
    if (!shape || !colour) {
      notes.push_back("block " + std::to_string(b.id()) + " (shape '" + b.shape() + "', colour '" +
                      b.colour() + "') is not scored: unknown shape or colour");
      continue;
    }
    Piece p;
    p.id = b.id();
    p.shape = *shape;
    p.colour = *colour;
    p.size = b.size();
    p.centre = {b.x(), b.y(), b.z()};
    p.rotation = rotation_of(b);
    p.yaw = b.yaw();
    p.level = b.level();
    p.held = b.held();
    p.off_board = b.off_board();
    p.support = b.support();
    out.push_back(p);
  }
  return out;
}

bool Stack::column() const {
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    if (pieces[k]->level != static_cast<int>(k)) return false;
    if (k > 0 && pieces[k]->support != pieces[k - 1]->id) return false;
  }
  return true;
}

std::vector<Stack> stacks_of(const std::vector<Piece>& pieces) {
  std::map<int, const Piece*> by_id;
  for (const Piece& p : pieces) by_id[p.id] = &p;
  // Each resting piece's bottom: down the supports to the one on the board.
  std::map<int, Stack> stacks;  // by the bottom's id
  for (const Piece& p : pieces) {
    if (!p.resting()) continue;
    const Piece* q = &p;
    for (int guard = 0; q->support >= 0 && guard < 1000; ++guard) {
      const auto it = by_id.find(q->support);
      if (it == by_id.end() || !it->second->resting()) break;
      q = it->second;
    }
    if (q->support >= 0 || q->level != 0) continue;  // its support is gone: not in a stack
    Stack& s = stacks[q->id];
    s.pieces.push_back(&p);
    s.height = std::max(s.height, p.level + 1);
  }
  std::vector<Stack> out;
  for (auto& [id, s] : stacks) {
    std::stable_sort(s.pieces.begin(), s.pieces.end(),
                     [](const Piece* a, const Piece* b) { return a->level < b->level; });
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<bool> in_rainbow_order(const std::vector<int>& colours) {
  // Longest strictly increasing subsequence, O(n^2) (a line holds a few blocks).
  const auto lis = [](const std::vector<int>& v) {
    const std::size_t n = v.size();
    std::vector<int> len(n, 1), prev(n, -1);
    int best = -1;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (v[j] < v[i] && len[j] + 1 > len[i]) {
          len[i] = len[j] + 1;
          prev[i] = static_cast<int>(j);
        }
      }
      if (best < 0 || len[i] > len[static_cast<std::size_t>(best)]) best = static_cast<int>(i);
    }
    std::vector<bool> in(n, false);
    for (int i = best; i >= 0; i = prev[static_cast<std::size_t>(i)])
      in[static_cast<std::size_t>(i)] = true;
    return in;
  };
  const std::vector<bool> forward = lis(colours);
  std::vector<int> reversed(colours.rbegin(), colours.rend());
  std::vector<bool> backward = lis(reversed);
  std::reverse(backward.begin(), backward.end());
  const auto count = [](const std::vector<bool>& v) {
    return std::count(v.begin(), v.end(), true);
  };
  return count(backward) > count(forward) ? backward : forward;
}

std::string id_list(const std::vector<const Piece*>& pieces) {
  std::ostringstream o;
  for (std::size_t i = 0; i < pieces.size(); ++i) o << (i > 0 ? ", " : "") << pieces[i]->id;
  return o.str();
}

std::string mm(double metres) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(0);
  o << metres * 1e3 << " mm";
  return o.str();
}

}  // namespace armlab::host::task::scoring
