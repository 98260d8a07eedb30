// The station's HTTP layer (cpp-httplib): the page's files, the API, the events stream and
// the access rules (the Host, the token, a state change's Origin and Content-Type; rules.hpp).
// Connections and threads are http_server.hpp's.
#include <httplib.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "armlab/common/endpoint.hpp"
#include "armlab/host/clients/host_clock.hpp"
#include "assets.hpp"
#include "core.hpp"
#include "http_server.hpp"
#include "rules.hpp"

namespace armlab::host::station {

namespace {

constexpr auto kFrameWait = std::chrono::milliseconds(1000);
constexpr int kMaxFrameWidth = 8192;
constexpr auto kStateWait = std::chrono::milliseconds(250);
constexpr int kBacklog = 1024;  // connections waiting for the accept (the kernel caps it)
constexpr const char* kCookie = "armlab_station";
constexpr std::size_t kCompressUpTo = 256 * 1024;  // [bytes] page files httplib may compress

// The text of `j` for the page. A string in it that is not UTF-8 (an error quoting a file's
// bytes) gets U+FFFD for each bad byte, where dump() would throw.
std::string to_text(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

bool same(std::string_view a, std::string_view b) {
  // Constant time for equal lengths.
  if (a.size() != b.size()) return false;
  unsigned char d = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    d = static_cast<unsigned char>(
        d | (static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i])));
  return d == 0;
}

std::string cookie_value(const httplib::Request& req, const std::string& name) {
  const std::string all = req.get_header_value("Cookie");
  std::size_t at = 0;
  while (at < all.size()) {
    const std::size_t end = std::min(all.find(';', at), all.size());
    std::string part = all.substr(at, end - at);
    part.erase(0, part.find_first_not_of(' '));
    if (part.rfind(name + "=", 0) == 0) return part.substr(name.size() + 1);
    at = end + 1;
  }
  return {};
}

void reply(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(to_text(body), "application/json");
}

void refuse(httplib::Response& res, int status, const std::string& why) {
  reply(res, status, json{{"error", why}});
}

}  // namespace

struct Station::Impl {
  explicit Impl(StationOptions o)
      : options(std::move(o)),
        endpoint(checked_listen(options)),
        observer(connect(false)),
        commander(connect(true)) {
    observer->set_stream_rate(options.stream_rate);
    feed = std::make_unique<Feed>(options, *observer);
    views = std::make_unique<Views>(options, *feed, log, calibration);
    jobs = std::make_unique<Jobs>(options, *commander, log, calibration, *views);
    if (!options.calibration.empty()) {
      views->load_calibration(options.calibration);
      log.add("calibration", "calibration from " + options.calibration.string());
    }
    routes();
    server.set_payload_max_length(options.http.max_body);  // the gate refused more already
    if (endpoint.port == 0)
      port = server.bind_to_any_port(endpoint.host);
    else
      port = server.bind_to_port(endpoint.host, endpoint.port) ? endpoint.port : -1;
    if (port <= 0) throw IoError("station: cannot listen on " + options.listen);
    server.widen_backlog(kBacklog);
  }

  // The listen address, checked before anything connects: off loopback only with a token.
  static Endpoint checked_listen(const StationOptions& o) {
    const Endpoint ep = parse_endpoint(o.listen, "--listen", true);
    if (!is_loopback(ep.host) && o.access_token.empty())
      throw Error("station: --listen " + o.listen +
                  " is not a loopback address: give an access token (--access-token-file)");
    if (o.camera.empty()) throw Error("station: give --camera HOST:PORT (armlab-hil --camera)");
    return ep;
  }

  std::unique_ptr<ControllerClient> connect(bool command) {
    const Endpoint ep = parse_endpoint(options.controller, "--controller", false);
    return std::make_unique<ControllerClient>(
        ep.host, ep.port, command ? "armlab-host station" : "armlab-host station (observer)",
        command, std::chrono::milliseconds(3000), options.controller_token);
  }

  // The first frame's tags, when no calibration was given: the arm is not moved for it.
  void calibrate_at_start() {
    if (!options.calibration.empty()) return;
    for (int i = 0; i < 50 && !stopping; ++i) {
      views->watch();
      if (views->summary()["frames"].get<std::uint64_t>() > 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    const auto why = views->calibrate_from_latest();
    if (why)
      log.add("calibration", "not calibrated from the first frame (" + *why + "): press Calibrate");
    else
      log.add("calibration", "calibrated from the tags of the first frame",
              views->summary()["calibration"]);
  }

  // The request's Host, token, and for a POST its Origin and Content-Type; refused here
  // (the answer set) unless all are right. The body has arrived whole, within its limit.
  bool admitted(const httplib::Request& req, httplib::Response& res) {
    const std::string host = req.get_header_value("Host");
    if (!host_allowed(host, endpoint.host, req.local_addr, options.http.hosts)) {
      refuse(res, 421,
             "Host " + quote(host) +
                 " is not this station's address (a loopback name, the listen address, or "
                 "one given to it)");
      return false;
    }
    if (!allowed(req, res)) {
      refuse(res, 401, "this station needs its access token (Authorization: Bearer, or ?token=)");
      return false;
    }
    if (req.method == "GET" || req.method == "HEAD") return true;
    const std::string origin = req.get_header_value("Origin");
    if (!same_origin(origin, host)) {
      refuse(res, 403,
             "Origin " + quote(origin) + " is not this station's page (http://" + host +
                 "): a page on another site may not send commands");
      return false;
    }
    const std::string type = req.get_header_value("Content-Type");
    if (!is_json_type(type)) {
      refuse(res, 415,
             "a command's body must be Content-Type application/json (this one is " +
                 (type.empty() ? std::string("not given") : quote(type)) + ")");
      return false;
    }
    return true;
  }

  bool allowed(const httplib::Request& req, httplib::Response& res) {
    if (options.access_token.empty()) return true;
    const std::string auth = req.get_header_value("Authorization");
    if (auth.rfind("Bearer ", 0) == 0 && same(auth.substr(7), options.access_token)) return true;
    if (same(cookie_value(req, kCookie), options.access_token)) return true;
    if (req.has_param("token") && same(req.get_param_value("token"), options.access_token)) {
      res.set_header("Set-Cookie", std::string(kCookie) + "=" + options.access_token +
                                       "; Path=/; HttpOnly; SameSite=Strict");
      return true;
    }
    return false;
  }

  json info() {
    json joints = json::array();
    for (const JointConfig& j : options.config.joints)
      joints.push_back(json{{"name", j.name}, {"lower", j.lower}, {"upper", j.upper}});
    json servos = json::array();
    for (const ServoConfig& s : options.config.servos)
      servos.push_back(json{{"id", s.id}, {"name", s.name}, {"joint", s.joint}});
    return json{{"arm", options.config.name},
                {"joints", std::move(joints)},
                {"arm_joints", options.config.arm_joint_count()},
                {"home", options.config.home},
                {"sleep", options.config.sleep},
                {"servos", std::move(servos)},
                {"controller", options.controller},
                {"camera", options.camera},
                {"twin", !options.hil.empty()},
                {"board", board_json(options.board)},
                {"views", views->summary()},
                {"commands", Station::command_names()},
                {"contests", json::array({"pick-n-sort", "pick-n-stack", "line-em-up",
                                          "stack-em-high", "to-the-sky"})}};
  }

  void routes() {
    server.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      return admitted(req, res) ? httplib::Server::HandlerResponse::Unhandled
                                : httplib::Server::HandlerResponse::Handled;
    });
    page_routes();
    query_routes();
    frame_route();
    events_route();
    command_route();
  }

  // The page's files, built into the binary.
  // A large script (three.js: 2.2 MB) goes as application/javascript with its charset, a
  // type httplib does not compress: it would brotli it at quality 11 for every page that
  // asks, seconds per megabyte on a busy core.
  void page_routes() {
    for (const Asset& a : assets()) {
      const std::string path = a.path == "/index.html" ? "/" : std::string(a.path);
      const bool large_script =
          a.body.size() > kCompressUpTo && a.type.find("javascript") != a.type.npos;
      const std::string type =
          large_script ? "application/javascript; charset=utf-8" : std::string(a.type);
      server.Get(path, [a, type](const httplib::Request&, httplib::Response& res) {
        res.set_header("Cache-Control", "no-cache");
        res.set_content(a.body.data(), a.body.size(), type.c_str());
      });
    }
    server.Get("/favicon.ico",
               [](const httplib::Request&, httplib::Response& res) { res.status = 204; });
  }

  // What the page asks about: the arm, the overlay, the twin's board, the job, the
  // recording, a pixel.
  void query_routes() {
    server.Get("/api/info", [this](const httplib::Request&, httplib::Response& res) {
      reply(res, 200, info());
    });
    server.Get("/api/overlay", [this](const httplib::Request&, httplib::Response& res) {
      reply(res, 200, views->overlay());
    });
    server.Get("/api/twin", [this](const httplib::Request&, httplib::Response& res) {
      try {
        reply(res, 200, twin_board(options));
      } catch (const std::exception& e) {
        refuse(res, options.hil.empty() ? 404 : 502, e.what());
      }
    });
    server.Get("/api/job", [this](const httplib::Request&, httplib::Response& res) {
      reply(res, 200, jobs->status());
    });
    server.Get("/api/recording.csv", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Content-Disposition", "attachment; filename=\"armlab-joints.csv\"");
      res.set_content(feed->csv(), "text/csv");
    });
    server.Get("/api/pixel", [this](const httplib::Request& req, httplib::Response& res) {
      try {
        const auto view = parse_view(
            req.get_param_value("view").empty() ? "colour" : req.get_param_value("view"));
        if (!view)
          throw Error("view " + quote(req.get_param_value("view")) +
                      " is not colour, depth or birdseye");
        const double u = std::stod(req.get_param_value("u"));
        const double v = std::stod(req.get_param_value("v"));
        reply(res, 200, views->pixel(*view, u, v));
      } catch (const std::invalid_argument&) {
        refuse(res, 400, "pixel: give u and v as numbers");
      } catch (const std::exception& e) {
        refuse(res, 400, e.what());
      }
    });
  }

  // ?width=: as wide as the page shows it (0 or none: full size), in steps of 16 px so that
  // a page that resizes shares the encodings; nullopt (and the refusal sent) when it is not
  // a width.
  static std::optional<int> frame_width(const httplib::Request& req, httplib::Response& res) {
    if (!req.has_param("width")) return 0;
    const std::string w = req.get_param_value("width");
    std::size_t used = 0;
    int width = 0;
    try {
      width = std::stoi(w, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != w.size() || width < 0 || width > kMaxFrameWidth) {
      refuse(res, 400,
             "width: " + quote(w) + " is not a width in pixels (0.." +
                 std::to_string(kMaxFrameWidth) + ")");
      return std::nullopt;
    }
    return (width + 15) / 16 * 16;
  }

  void frame_route() {
    server.Get(R"(/api/frame/(\w+)\.jpg)", [this](const httplib::Request& req,
                                                  httplib::Response& res) {
      const auto view = parse_view(req.matches[1].str());
      if (!view) return refuse(res, 404, "no view '" + req.matches[1].str() + "'");
      std::uint64_t after = 0;
      try {
        if (req.has_param("after")) after = std::stoull(req.get_param_value("after"));
      } catch (const std::exception&) {
        return refuse(res, 400,
                      "after: " + quote(req.get_param_value("after")) + " is not a frame index");
      }
      const auto width = frame_width(req, res);
      if (!width) return;
      const auto jpeg = views->jpeg(*view, after, kFrameWait, *width);
      if (!jpeg) {
        if (*view == View::kBirdseye && !views->summary()["calibrated"].get<bool>())
          return refuse(res, 409, "the bird's-eye view needs a calibration (press Calibrate)");
        res.status = 204;
        return;
      }
      res.set_header("Cache-Control", "no-store");
      res.set_header("X-Frame-Index", std::to_string(jpeg->index));
      res.set_header("X-Frame-Stamp", std::to_string(jpeg->stamp));
      res.set_header("X-Frame-Scale", std::to_string(jpeg->scale));
      res.set_content(jpeg->bytes, "image/jpeg");
    });
  }

  // Server-Sent Events: the state at the stream rate, the log's new lines.
  void events_route() {
    server.Get("/api/events", [this](const httplib::Request&, httplib::Response& res) {
      if (!on_events_lane()) {
        res.set_header("Retry-After", "5");
        return refuse(res, 503,
                      "the station serves at most " + std::to_string(options.http.event_streams) +
                          " event streams at once: close another page of it, then reload");
      }
      res.set_header("Cache-Control", "no-store");
      const std::uint64_t last = log.last();
      auto seq = std::make_shared<std::uint64_t>(last > 50 ? last - 50 : 0);
      auto stamp = std::make_shared<std::int64_t>(0);
      res.set_chunked_content_provider("text/event-stream",
                                       [this, seq, stamp](std::size_t, httplib::DataSink& sink) {
                                         if (stopping) return false;
                                         std::string out;
                                         if (auto s = feed->next(*stamp, kStateWait)) {
                                           (*s)["job"] = jobs->status();
                                           (*s)["camera"] = views->summary();
                                           (*s)["sent_ms"] = wall_ms();
                                           out += "event: state\ndata: " + to_text(*s) + "\n\n";
                                         }
                                         for (const json& e : log.since(*seq))
                                           out += "event: log\ndata: " + to_text(e) + "\n\n";
                                         if (out.empty()) out = ": waiting for the controller\n\n";
                                         return sink.write(out.data(), out.size());
                                       });
    });
  }

  json emergency_stop() {
    jobs->interrupt();
    // On the commands' thread, as every command the station sends the controller: in
    // lockstep only the station's own threads may wait on the clock.
    (void)jobs->run_now([this] {
      observer->emergency_stop();
      return json{{"stopped", true}};
    });
    log.add("emergency-stop", "emergency stop");
    return json{{"stopped", true}};
  }

  void command_route() {
    server.Post(R"(/api/command/([a-z-]+))",
                [this](const httplib::Request& req, httplib::Response& res) {
                  const std::string name = req.matches[1].str();
                  json body = json::object();
                  if (!req.body.empty()) {
                    const int depth = options.http.max_json_depth;
                    if (json_depth(req.body, depth) > depth)
                      return refuse(res, 400,
                                    name + ": the body nests arrays and objects deeper than " +
                                        std::to_string(depth) + " levels");
                    body = json::parse(req.body, nullptr, false);
                    if (body.is_discarded() || !body.is_object())
                      return refuse(res, 400, name + ": the body is not a JSON object");
                  }
                  try {
                    if (name == "emergency-stop") return reply(res, 200, emergency_stop());
                    if (!jobs->handles(name))
                      return refuse(res, 404, "command " + quote(name) + " is not known");
                    reply(res, 200, jobs->command(name, body));
                  } catch (const Busy& e) {
                    refuse(res, 409, e.what());
                  } catch (const std::exception& e) {
                    log.add("refused", name + ": " + e.what());
                    refuse(res, 400, e.what());
                  }
                });
  }

  StationOptions options;
  Endpoint endpoint;
  std::unique_ptr<ControllerClient> observer, commander;
  EventLog log;
  CalibrationStore calibration;
  std::unique_ptr<Feed> feed;
  std::unique_ptr<Views> views;
  std::unique_ptr<Jobs> jobs;
  StationServer server{options.http};
  int port = -1;
  std::atomic<bool> stopping{false};
};

namespace {
// Lockstep: waits on the simulated clock (letting it move on) until `flag` is up, or the
// emulator owning the clock has gone.
void drive_until(const std::atomic<bool>& flag) {
  try {
    while (!flag) (void)clock::sleep_for(std::chrono::milliseconds(100), &flag);
  } catch (const IoError& e) {
    spdlog::warn("station: {}", e.what());
  }
}
}  // namespace

Station::Station(StationOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}

Station::~Station() {
  stop();
  impl_->jobs->stop();
  impl_->views->stop();
  impl_->feed->stop();
}

std::uint16_t Station::port() const noexcept {
  return static_cast<std::uint16_t>(impl_->port);
}

void Station::run() {
  std::thread calibrate([this] { impl_->calibrate_at_start(); });
  if (clock::simulated() == nullptr) {
    impl_->server.listen_after_bind();
  } else {
    // Lockstep: this thread is the host's driver on the simulated clock, which moves only
    // while it waits there; the HTTP server listens on a thread that never touches it.
    std::thread listen([this] { impl_->server.listen_after_bind(); });
    drive_until(impl_->stopping);
    impl_->server.shut();
    listen.join();
    // The threads that wait on the clock end only as it moves on (a move in progress, the
    // state stream): they are stopped while this thread keeps driving it.
    std::atomic<bool> down{false};
    std::thread teardown([this, &down] {
      impl_->jobs->stop();
      impl_->views->stop();
      impl_->feed->stop();
      down = true;
    });
    drive_until(down);
    teardown.join();
  }
  calibrate.join();
}

void Station::stop() {
  impl_->stopping = true;
  impl_->server.shut();
}

std::vector<std::string> Station::command_names() {
  std::vector<std::string> all{"emergency-stop"};
  const auto jobs = Jobs::names();
  all.insert(all.end(), jobs.begin(), jobs.end());
  return all;
}

}  // namespace armlab::host::station
