// Line 'em up's lines: the largest set of centres within a tolerance of one straight line.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "score_pieces.hpp"

namespace armlab::host::task::scoring {

namespace {

using Points = std::vector<Eigen::Vector2d>;

// The total-least-squares line through the points `set` picks.
void fit(const Points& c, const std::vector<std::size_t>& set, Line& l) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (std::size_t i : set) mean += c[i];
  mean /= static_cast<double>(set.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (std::size_t i : set) cov += (c[i] - mean) * (c[i] - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  l.point = mean;
  l.direction = es.eigenvectors().col(1).normalized();  // the larger eigenvalue's
}

double distance(const Line& l, const Eigen::Vector2d& p) {
  const Eigen::Vector2d d = p - l.point;
  return std::abs(d.x() * l.direction.y() - d.y() * l.direction.x());
}

// Sorts `set` along the line and fills the line's extent and worst distance.
void measure(const Points& c, const std::vector<const Piece*>& pieces, Line& l) {
  const auto t = [&](std::size_t i) { return (c[i] - l.point).dot(l.direction); };
  std::sort(l.members.begin(), l.members.end(),
            [&](std::size_t a, std::size_t b) { return t(a) < t(b); });
  l.worst = 0;
  for (std::size_t i : l.members) l.worst = std::max(l.worst, distance(l, c[i]));
  l.t_min = t(l.members.front()) - pieces[l.members.front()]->size / 2;
  l.t_max = t(l.members.back()) + pieces[l.members.back()]->size / 2;
  l.length = l.t_max - l.t_min;
}

// From the candidates near the line through two centres: the longest run along it that is
// short enough, refitted, dropping the farthest centre until every one is near the fit.
std::optional<Line> grow(const Points& c, const std::vector<const Piece*>& pieces, std::size_t a,
                         std::size_t b, double tol, double max_length) {
  Line l;
  l.point = c[a];
  l.direction = (c[b] - c[a]).normalized();
  for (std::size_t i = 0; i < c.size(); ++i)
    if (distance(l, c[i]) <= tol) l.members.push_back(i);
  measure(c, pieces, l);
  // The longest window under max_length.
  std::size_t best_from = 0, best_n = 0;
  for (std::size_t from = 0, to = 0; from < l.members.size(); ++from) {
    to = std::max(to, from);
    const auto edge = [&](std::size_t k, double sign) {
      const std::size_t i = l.members[k];
      return (c[i] - l.point).dot(l.direction) + sign * pieces[i]->size / 2;
    };
    while (to + 1 < l.members.size() && edge(to + 1, 1) - edge(from, -1) < max_length) ++to;
    if (edge(to, 1) - edge(from, -1) < max_length && to - from + 1 > best_n) {
      best_from = from;
      best_n = to - from + 1;
    }
  }
  l.members = std::vector<std::size_t>(l.members.begin() + static_cast<long>(best_from),
                                       l.members.begin() + static_cast<long>(best_from + best_n));
  while (l.members.size() >= 2) {
    fit(c, l.members, l);
    measure(c, pieces, l);
    if (l.worst <= tol && l.length < max_length) return l;
    // Drop the farthest from the fit (or an end when it is only too long).
    auto worst = std::max_element(l.members.begin(), l.members.end(), [&](auto x, auto y) {
      return distance(l, c[x]) < distance(l, c[y]);
    });
    if (l.worst <= tol)
      worst = distance(l, c[l.members.front()]) > distance(l, c[l.members.back()])
                  ? l.members.begin()
                  : l.members.end() - 1;
    l.members.erase(worst);
  }
  return std::nullopt;
}

}  // namespace

std::optional<Line> find_line(const std::vector<const Piece*>& candidates, double tolerance,
                              double max_length) {
  Points c;
  for (const Piece* p : candidates) c.push_back(p->centre.head<2>());
  std::optional<Line> best;
  for (std::size_t a = 0; a < c.size(); ++a) {
    for (std::size_t b = a + 1; b < c.size(); ++b) {
      if ((c[b] - c[a]).norm() < 1e-9) continue;
      const std::optional<Line> l = grow(c, candidates, a, b, tolerance, max_length);
      if (!l) continue;
      if (!best || l->members.size() > best->members.size() ||
          (l->members.size() == best->members.size() && l->worst < best->worst - 1e-12))
        best = l;
    }
  }
  return best;
}

}  // namespace armlab::host::task::scoring
