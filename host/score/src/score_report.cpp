// A score report as JSON and as text.
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "armlab/host/score/score.hpp"

namespace armlab::host::task {

std::string to_json(const ScoreReport& r) {
  nlohmann::json lines = nlohmann::json::array();
  for (const ScoreLine& l : r.lines)
    lines.push_back(
        {{"rule", l.rule}, {"count", l.count}, {"points", l.points}, {"detail", l.detail}});
  const nlohmann::json j{{"contest", std::string(contest::to_string(r.contest))},
                         {"level", r.level},
                         {"lines", lines},
                         {"points", r.points},
                         {"bonus", r.bonus},
                         {"bonus_available", r.bonus_available},
                         {"bonus_detail", r.bonus_detail},
                         {"total", r.total},
                         {"full", r.full},
                         {"time_s", r.time_used},
                         {"time_given", r.time_given},
                         {"time_limit_s", r.time_limit},
                         {"on_time", r.on_time},
                         {"notes", r.notes}};
  return j.dump();
}

std::string to_text(const ScoreReport& r) {
  std::ostringstream o;
  o << contest::to_string(r.contest) << " level " << r.level << "\n";
  for (const ScoreLine& l : r.lines) {
    o << "  " << std::left << std::setw(64) << l.rule << std::right << std::setw(4) << l.count
      << std::setw(6) << l.points;
    if (!l.detail.empty()) o << "  (" << l.detail << ")";
    o << "\n";
  }
  o << std::fixed << std::setprecision(1) << "time " << r.time_used << " s of " << r.time_limit
    << " s (" << (r.time_given ? "as given" : "from the twin's truth") << "), "
    << (r.on_time ? "on time" : "over time") << "\n";
  o << "on-time bonus " << r.bonus << " of " << r.bonus_available << " (" << r.bonus_detail
    << ")\n";
  for (const std::string& n : r.notes) o << "note: " << n << "\n";
  o << "total " << r.total << " of " << r.full << "\n";
  return o.str();
}

}  // namespace armlab::host::task
