#include "armlab/controller/session_pool.hpp"

#include <algorithm>

namespace armlab::controller {

std::vector<SessionPool::Entry>::iterator SessionPool::oldest(Place p) {
  auto best = entries_.end();
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    if (it->place != p) continue;
    // Marked before unmarked, then the older step first.
    if (best == entries_.end() || (it->marked && !best->marked) ||
        (it->marked == best->marked && it->since < best->since))
      best = it;
  }
  return best;
}

SessionPool::Entry* SessionPool::entry(std::uint32_t id) noexcept {
  for (Entry& e : entries_) {
    if (e.id == id) return &e;
  }
  return nullptr;
}

void SessionPool::touch(std::uint32_t id, Clock::time_point now) noexcept {
  Entry* e = entry(id);
  if (e != nullptr && e->place == Place::kWaiting) e->since = now;
}

void SessionPool::mark(std::uint32_t id) noexcept {
  Entry* e = entry(id);
  if (e != nullptr && e->place == Place::kWaiting) e->marked = true;
}

std::vector<SessionPool::Entry>::const_iterator SessionPool::find(std::uint32_t id) const noexcept {
  return std::find_if(entries_.begin(), entries_.end(),
                      [id](const Entry& e) { return e.id == id; });
}

std::uint32_t SessionPool::open(std::uint32_t id, Clock::time_point now) {
  if (limits_.max_waiting == 0) return id;
  std::uint32_t evicted = 0;
  if (count(Place::kWaiting) >= limits_.max_waiting) {
    const auto it = oldest(Place::kWaiting);
    evicted = it->id;
    entries_.erase(it);
  }
  entries_.push_back({id, Place::kWaiting, now});
  return evicted;
}

SessionPool::Place SessionPool::admit(std::uint32_t id, Clock::time_point now,
                                      std::uint32_t& evicted) {
  evicted = 0;
  const auto at = find(id);
  if (at == entries_.end()) return Place::kNone;
  if (at->place != Place::kWaiting) return at->place;
  const auto index = static_cast<std::size_t>(at - entries_.begin());
  Place to = Place::kRegular;
  if (count(Place::kRegular) >= limits_.max_clients) {
    if (limits_.reserved == 0) return Place::kWaiting;  // no room: it waits on, to its deadline
    if (count(Place::kReserved) >= limits_.reserved) {
      const auto old = oldest(Place::kReserved);
      evicted = old->id;
      old->place = Place::kNone;  // out of every count until its close removes it
    }
    to = Place::kReserved;
  }
  entries_[index].place = to;
  entries_[index].since = now;
  return to;
}

void SessionPool::close(std::uint32_t id) noexcept {
  const auto at = find(id);
  if (at != entries_.end()) entries_.erase(at);
}

SessionPool::Place SessionPool::place(std::uint32_t id) const noexcept {
  const auto at = find(id);
  return at == entries_.end() ? Place::kNone : at->place;
}

std::size_t SessionPool::count(Place p) const noexcept {
  return static_cast<std::size_t>(std::count_if(entries_.begin(), entries_.end(),
                                                [p](const Entry& e) { return e.place == p; }));
}

std::uint32_t SessionPool::expired(Clock::time_point now) const noexcept {
  std::uint32_t id = 0;
  Clock::time_point first{};
  for (const Entry& e : entries_) {
    if (e.place != Place::kReserved || now - e.since < limits_.reserved_lifetime) continue;
    if (id == 0 || e.since < first) {
      id = e.id;
      first = e.since;
    }
  }
  return id;
}

}  // namespace armlab::controller
