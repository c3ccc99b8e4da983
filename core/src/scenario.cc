#include "riskmpc/core/scenario.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace riskmpc {

double RandomValue::Sample(std::mt19937_64& rng) const {
  if (!is_random()) return low;
  // Explicit mapping of 53 random bits, identical on every platform.
  const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return low + (high - low) * u;
}

Polyline RouteSpec::Build(std::mt19937_64& rng, double resolution) const {
  std::vector<Point2> pts{start};
  Point2 p = start;
  double h = heading_deg * M_PI / 180.0;
  for (const RouteSegment& seg : segments) {
    if (seg.type == RouteSegment::Type::kStraight) {
      const double len = seg.length.Sample(rng);
      const int n = std::max(1, static_cast<int>(std::ceil(len / resolution)));
      const Point2 dir(std::cos(h), std::sin(h));
      for (int i = 1; i <= n; ++i) pts.push_back(p + dir * (len * i / n));
      p += dir * len;
    } else if (seg.type == RouteSegment::Type::kArc) {
      const double radius = seg.radius.Sample(rng);
      const double angle = seg.angle_deg.Sample(rng) * M_PI / 180.0;
      const double sign = angle >= 0.0 ? 1.0 : -1.0;
      // Centre to the left (positive angle) or right of the heading.
      const Point2 centre =
          p + sign * radius * Point2(-std::sin(h), std::cos(h));
      const double a0 = std::atan2(p.y() - centre.y(), p.x() - centre.x());
      const int n = std::max(
          2,
          static_cast<int>(std::ceil(std::abs(angle) * radius / resolution)));
      for (int i = 1; i <= n; ++i) {
        const double a = a0 + angle * i / n;
        pts.push_back(centre + radius * Point2(std::cos(a), std::sin(a)));
      }
      p = pts.back();
      h += angle;
    } else {  // lane change: cosine S-curve of the lateral offset
      const double len = seg.length.Sample(rng);
      const double off = seg.offset.Sample(rng);
      const Point2 dir(std::cos(h), std::sin(h));
      const Point2 nrm(-dir.y(), dir.x());
      const int n = std::max(2, static_cast<int>(std::ceil(len / resolution)));
      for (int i = 1; i <= n; ++i) {
        const double f = static_cast<double>(i) / n;
        pts.push_back(p + dir * (len * f) +
                      nrm * (off * 0.5 * (1.0 - std::cos(M_PI * f))));
      }
      p = pts.back();
    }
  }
  return Polyline(pts);
}

double Scenario::SafetyRadius() const {
  if (safety_radius > 0.0) return safety_radius;
  const double ego_half = 0.5 * std::hypot(ego.length, ego.width);
  double r = 0.0;
  for (const AgentSpec& a : agents) {
    r = std::max(r, ego_half + 0.5 * std::hypot(a.length, a.width));
  }
  return r > 0.0 ? r : 2.0 * ego_half;
}

bool Scenario::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = source + ": " + m;
    return false;
  };
  if (!(ts > 0.0)) return fail("ts must be > 0");
  if (steps < 1) return fail("steps must be >= 1");
  if (!(ego.reference_speed >= 0.0))
    return fail("ego.reference.speed must be >= 0");
  if (!(ego.waypoint_spacing > 0.0))
    return fail("ego.reference.spacing must be > 0");
  if (ego.path.segments.empty()) return fail("ego.reference.route is empty");
  if (!(road.left_limit > road.right_limit)) {
    return fail("road.lateral_limits: right limit must be below the left");
  }
  for (const AgentSpec& a : agents) {
    if (!(a.length > 0.0 && a.width > 0.0)) {
      return fail("agent '" + a.name + "': length and width must be > 0");
    }
    if (a.route.segments.empty())
      return fail("agent '" + a.name + "': empty route");
  }
  return true;
}

// ---------------------------------------------------------------------------
// YAML reading with strict keys and line numbers.
namespace {

struct ParseError {
  std::string message;
};

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& path,
                         const std::string& what) const {
    std::ostringstream os;
    os << source_;
    if (node.IsDefined() && node.Mark().line >= 0)
      os << ":" << node.Mark().line + 1;
    os << ": " << (path.empty() ? "" : "key '" + path + "': ") << what;
    throw ParseError{os.str()};
  }

  // Checks that a map has only the given keys.
  void Keys(const YAML::Node& map, const std::string& path,
            std::initializer_list<const char*> allowed) const {
    if (!map.IsMap()) Fail(map, path, "expected a mapping");
    std::set<std::string> ok(allowed.begin(), allowed.end());
    for (const auto& kv : map) {
      const std::string key = kv.first.as<std::string>();
      if (!ok.count(key)) {
        std::string list;
        for (const auto& k : ok) list += (list.empty() ? "" : ", ") + k;
        Fail(kv.first, Join(path, key), "unknown key (allowed: " + list + ")");
      }
    }
  }

  static std::string Join(const std::string& a, const std::string& b) {
    return a.empty() ? b : a + "." + b;
  }

  YAML::Node Required(const YAML::Node& map, const std::string& path,
                      const char* key) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined()) Fail(map, Join(path, key), "missing");
    return n;
  }

  double Number(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) Fail(n, path, "expected a number");
    double v;
    if (!YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
      Fail(n, path, "expected a finite number, got '" + n.Scalar() + "'");
    }
    return v;
  }
  double Number(const YAML::Node& map, const std::string& path, const char* key,
                double fallback) const {
    const YAML::Node n = map[key];
    return n.IsDefined() ? Number(n, Join(path, key)) : fallback;
  }
  double Positive(const YAML::Node& map, const std::string& path,
                  const char* key, double fallback) const {
    const double v = Number(map, path, key, fallback);
    if (!(v > 0.0)) Fail(map[key], Join(path, key), "must be > 0");
    return v;
  }
  int Integer(const YAML::Node& map, const std::string& path, const char* key,
              int fallback) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined()) return fallback;
    int v;
    if (!n.IsScalar() || !YAML::convert<int>::decode(n, v)) {
      Fail(n, Join(path, key), "expected an integer");
    }
    return v;
  }
  std::string String(const YAML::Node& map, const std::string& path,
                     const char* key, const std::string& fallback) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined()) return fallback;
    if (!n.IsScalar()) Fail(n, Join(path, key), "expected a string");
    return n.Scalar();
  }
  Point2 Point(const YAML::Node& n, const std::string& path) const {
    if (!n.IsSequence() || n.size() != 2) Fail(n, path, "expected [x, y]");
    return Point2(Number(n[0], path + "[0]"), Number(n[1], path + "[1]"));
  }
  // A number or {uniform: [low, high]}.
  RandomValue Random(const YAML::Node& n, const std::string& path) const {
    if (n.IsScalar()) return RandomValue::Fixed(Number(n, path));
    Keys(n, path, {"uniform"});
    const YAML::Node u = Required(n, path, "uniform");
    if (!u.IsSequence() || u.size() != 2) {
      Fail(u, Join(path, "uniform"), "expected [low, high]");
    }
    RandomValue r{Number(u[0], path + ".uniform[0]"),
                  Number(u[1], path + ".uniform[1]")};
    if (r.high < r.low) Fail(u, Join(path, "uniform"), "high is below low");
    return r;
  }
  RandomValue Random(const YAML::Node& map, const std::string& path,
                     const char* key, double fallback) const {
    const YAML::Node n = map[key];
    return n.IsDefined() ? Random(n, Join(path, key))
                         : RandomValue::Fixed(fallback);
  }

  RouteSpec Route(const YAML::Node& parent, const std::string& path,
                  const YAML::Node& start_node, double heading_deg) const {
    RouteSpec route;
    route.start = Point(start_node, Join(path, "start"));
    route.heading_deg = heading_deg;
    const std::string rpath = Join(path, "route");
    const YAML::Node list = Required(parent, path, "route");
    if (!list.IsSequence() || list.size() == 0) {
      Fail(list, rpath, "expected a non-empty list of segments");
    }
    for (size_t i = 0; i < list.size(); ++i) {
      const YAML::Node item = list[i];
      const std::string ipath = rpath + "[" + std::to_string(i) + "]";
      Keys(item, ipath, {"straight", "arc", "lane_change"});
      if (item.size() != 1) Fail(item, ipath, "one segment per list item");
      RouteSegment seg;
      if (item["straight"]) {
        seg.type = RouteSegment::Type::kStraight;
        seg.length = Random(item["straight"], ipath + ".straight");
        if (!(seg.length.low > 0.0))
          Fail(item, ipath + ".straight", "must be > 0");
      } else if (item["arc"]) {
        const YAML::Node a = item["arc"];
        const std::string apath = ipath + ".arc";
        Keys(a, apath, {"radius", "angle_deg"});
        seg.type = RouteSegment::Type::kArc;
        seg.radius = Random(Required(a, apath, "radius"), apath + ".radius");
        seg.angle_deg =
            Random(Required(a, apath, "angle_deg"), apath + ".angle_deg");
        if (!(seg.radius.low > 0.0)) Fail(a, apath + ".radius", "must be > 0");
      } else {
        const YAML::Node a = item["lane_change"];
        const std::string apath = ipath + ".lane_change";
        Keys(a, apath, {"length", "offset"});
        seg.type = RouteSegment::Type::kLaneChange;
        seg.length = Random(Required(a, apath, "length"), apath + ".length");
        seg.offset = Random(Required(a, apath, "offset"), apath + ".offset");
        if (!(seg.length.low > 0.0)) Fail(a, apath + ".length", "must be > 0");
      }
      route.segments.push_back(seg);
    }
    return route;
  }

  Scenario Parse(const YAML::Node& root) const {
    Scenario s;
    s.source = source_;
    Keys(root, "",
         {"name", "description", "ts", "steps", "safety_radius",
          "observation_noise_std", "ego", "road", "agents"});
    s.name = String(root, "", "name", "");
    if (s.name.empty()) Fail(root, "name", "missing");
    s.description = String(root, "", "description", "");
    s.ts = Positive(root, "", "ts", 0.1);
    s.steps = Integer(root, "", "steps", 400);
    if (s.steps < 1) Fail(root["steps"], "steps", "must be >= 1");
    const YAML::Node r = root["safety_radius"];
    if (r.IsDefined() && !(r.IsScalar() && r.Scalar() == "auto")) {
      s.safety_radius = Positive(root, "", "safety_radius", 1.0);
    }
    s.observation_noise_std = Number(root, "", "observation_noise_std", 0.0);
    if (s.observation_noise_std < 0.0) {
      Fail(root["observation_noise_std"], "observation_noise_std",
           "must be >= 0");
    }

    const YAML::Node ego = Required(root, "", "ego");
    Keys(ego, "ego",
         {"start", "heading_deg", "speed", "length", "width", "reference"});
    const Point2 p0 = Point(Required(ego, "ego", "start"), "ego.start");
    const double h0 = Number(ego, "ego", "heading_deg", 0.0);
    s.ego.start = EgoState(p0.x(), p0.y(), h0 * M_PI / 180.0,
                           Number(ego, "ego", "speed", 0.0));
    if (s.ego.start[kV] < 0.0) Fail(ego["speed"], "ego.speed", "must be >= 0");
    s.ego.length = Positive(ego, "ego", "length", 4.69);
    s.ego.width = Positive(ego, "ego", "width", 1.85);
    const YAML::Node ref = Required(ego, "ego", "reference");
    Keys(ref, "ego.reference", {"speed", "spacing", "route"});
    s.ego.reference_speed = Number(ref, "ego.reference", "speed", 5.0);
    if (s.ego.reference_speed < 0.0) {
      Fail(ref["speed"], "ego.reference.speed", "must be >= 0");
    }
    s.ego.waypoint_spacing = Positive(ref, "ego.reference", "spacing", 0.5);
    s.ego.path = Route(ref, "ego.reference", ego["start"], h0);

    const YAML::Node road = root["road"];
    if (road.IsDefined()) {
      Keys(road, "road", {"lateral_limits", "lines"});
      const YAML::Node lim = road["lateral_limits"];
      if (lim.IsDefined()) {
        if (!lim.IsSequence() || lim.size() != 2) {
          Fail(lim, "road.lateral_limits", "expected [right, left]");
        }
        s.road.right_limit = Number(lim[0], "road.lateral_limits[0]");
        s.road.left_limit = Number(lim[1], "road.lateral_limits[1]");
        if (!(s.road.left_limit > s.road.right_limit)) {
          Fail(lim, "road.lateral_limits",
               "right limit must be below the left");
        }
      }
      const YAML::Node lines = road["lines"];
      if (lines.IsDefined()) {
        if (!lines.IsSequence()) Fail(lines, "road.lines", "expected a list");
        for (size_t i = 0; i < lines.size(); ++i) {
          const std::string lp = "road.lines[" + std::to_string(i) + "]";
          if (!lines[i].IsSequence() || lines[i].size() < 2) {
            Fail(lines[i], lp, "expected a list of at least two [x, y]");
          }
          std::vector<Point2> pts;
          for (size_t j = 0; j < lines[i].size(); ++j) {
            pts.push_back(
                Point(lines[i][j], lp + "[" + std::to_string(j) + "]"));
          }
          s.road.lines.push_back(pts);
        }
      }
    }

    const YAML::Node agents = root["agents"];
    if (agents.IsDefined()) {
      if (!agents.IsSequence()) Fail(agents, "agents", "expected a list");
      for (size_t i = 0; i < agents.size(); ++i) {
        const YAML::Node a = agents[i];
        const std::string ap = "agents[" + std::to_string(i) + "]";
        Keys(a, ap,
             {"name", "kind", "length", "width", "start", "heading_deg",
              "route", "speed", "speed_noise", "speed_windows", "start_time",
              "start_offset", "accel_limit"});
        AgentSpec spec;
        spec.name = String(a, ap, "name", "agent" + std::to_string(i));
        spec.kind = String(a, ap, "kind", "car");
        if (spec.kind != "car" && spec.kind != "pedestrian") {
          Fail(a["kind"], ap + ".kind",
               "must be car or pedestrian, got '" + spec.kind + "'");
        }
        spec.length =
            Positive(a, ap, "length", spec.kind == "car" ? 4.69 : 0.6);
        spec.width = Positive(a, ap, "width", spec.kind == "car" ? 1.85 : 0.6);
        spec.route = Route(a, ap, Required(a, ap, "start"),
                           Number(a, ap, "heading_deg", 0.0));
        spec.speed = Random(Required(a, ap, "speed"), ap + ".speed");
        if (spec.speed.low < 0.0)
          Fail(a["speed"], ap + ".speed", "must be >= 0");
        const YAML::Node noise = a["speed_noise"];
        if (noise.IsDefined()) {
          Keys(noise, ap + ".speed_noise", {"std", "tau"});
          spec.speed_noise_std = Number(noise, ap + ".speed_noise", "std", 0.0);
          if (spec.speed_noise_std < 0.0) {
            Fail(noise["std"], ap + ".speed_noise.std", "must be >= 0");
          }
          spec.speed_noise_tau =
              Positive(noise, ap + ".speed_noise", "tau", 1.0);
        }
        const YAML::Node win = a["speed_windows"];
        if (win.IsDefined()) {
          if (!win.IsSequence())
            Fail(win, ap + ".speed_windows", "expected a list");
          for (size_t j = 0; j < win.size(); ++j) {
            const std::string wp =
                ap + ".speed_windows[" + std::to_string(j) + "]";
            Keys(win[j], wp, {"from", "to", "speed"});
            SpeedWindow w{Number(Required(win[j], wp, "from"), wp + ".from"),
                          Number(Required(win[j], wp, "to"), wp + ".to"),
                          Number(Required(win[j], wp, "speed"), wp + ".speed")};
            if (!(w.to > w.from)) Fail(win[j], wp, "'to' must exceed 'from'");
            if (w.speed < 0.0) Fail(win[j], wp + ".speed", "must be >= 0");
            spec.speed_windows.push_back(w);
          }
        }
        spec.start_time = Random(a, ap, "start_time", 0.0);
        spec.start_offset = Random(a, ap, "start_offset", 0.0);
        if (spec.start_offset.low < 0.0) {
          Fail(a["start_offset"], ap + ".start_offset", "must be >= 0");
        }
        spec.accel_limit = Positive(a, ap, "accel_limit", 3.0);
        s.agents.push_back(spec);
      }
    }
    return s;
  }

 private:
  std::string source_;
};

bool LooksLikePath(const std::string& s) {
  return s.find('/') != std::string::npos ||
         (s.size() > 5 && (s.substr(s.size() - 5) == ".yaml" ||
                           s.substr(s.size() - 4) == ".yml"));
}

}  // namespace

std::optional<Scenario> ParseScenario(const std::string& yaml_text,
                                      const std::string& source,
                                      std::string* error) {
  try {
    const YAML::Node root = YAML::Load(yaml_text);
    if (!root.IsDefined() || root.IsNull()) {
      if (error) *error = source + ": empty file";
      return std::nullopt;
    }
    Scenario s = Reader(source).Parse(root);
    if (!s.IsValid(error)) return std::nullopt;
    return s;
  } catch (const ParseError& e) {
    if (error) *error = e.message;
  } catch (const YAML::Exception& e) {
    if (error) {
      *error = source + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg;
    }
  }
  return std::nullopt;
}

std::string ScenarioDirectory() {
  if (const char* env = std::getenv("RISKMPC_SCENARIO_DIR")) return env;
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(RISKMPC_SOURCE_SCENARIO_DIR, ec)) {
    return RISKMPC_SOURCE_SCENARIO_DIR;
  }
  if (fs::is_directory(RISKMPC_INSTALL_SCENARIO_DIR, ec)) {
    return RISKMPC_INSTALL_SCENARIO_DIR;
  }
  // An installed tree moved elsewhere: <prefix>/bin/<program> next to
  // <prefix>/share/riskmpc/scenarios.
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path rel =
        exe.parent_path().parent_path() / "share" / "riskmpc" / "scenarios";
    if (fs::is_directory(rel, ec)) return rel.string();
  }
  return RISKMPC_INSTALL_SCENARIO_DIR;
}

std::vector<std::string> ShippedScenarioNames() {
  namespace fs = std::filesystem;
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(ScenarioDirectory(), ec)) {
    if (entry.path().extension() == ".yaml") {
      names.push_back(entry.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::optional<Scenario> LoadScenario(const std::string& name_or_path,
                                     std::string* error) {
  const std::string path =
      LooksLikePath(name_or_path)
          ? name_or_path
          : ScenarioDirectory() + "/" + name_or_path + ".yaml";
  std::ifstream in(path);
  if (!in) {
    if (error) {
      *error =
          LooksLikePath(name_or_path)
              ? "cannot open scenario file '" + path + "'"
              : "unknown scenario '" + name_or_path + "' (no " + path + ")";
    }
    return std::nullopt;
  }
  std::stringstream buf;
  buf << in.rdbuf();
  return ParseScenario(buf.str(), path, error);
}

// ---------------------------------------------------------------------------
namespace {

void EmitRandom(YAML::Emitter& out, const RandomValue& v) {
  if (!v.is_random()) {
    out << v.low;
  } else {
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "uniform" << YAML::Value
        << YAML::Flow << YAML::BeginSeq << v.low << v.high << YAML::EndSeq
        << YAML::EndMap;
  }
}

void EmitPoint(YAML::Emitter& out, const Point2& p) {
  out << YAML::Flow << YAML::BeginSeq << p.x() << p.y() << YAML::EndSeq;
}

void EmitRoute(YAML::Emitter& out, const RouteSpec& r) {
  out << YAML::Key << "route" << YAML::Value << YAML::BeginSeq;
  for (const RouteSegment& s : r.segments) {
    out << YAML::BeginMap;
    if (s.type == RouteSegment::Type::kStraight) {
      out << YAML::Key << "straight" << YAML::Value;
      EmitRandom(out, s.length);
    } else if (s.type == RouteSegment::Type::kArc) {
      out << YAML::Key << "arc" << YAML::Value << YAML::BeginMap;
      out << YAML::Key << "radius" << YAML::Value;
      EmitRandom(out, s.radius);
      out << YAML::Key << "angle_deg" << YAML::Value;
      EmitRandom(out, s.angle_deg);
      out << YAML::EndMap;
    } else {
      out << YAML::Key << "lane_change" << YAML::Value << YAML::BeginMap;
      out << YAML::Key << "length" << YAML::Value;
      EmitRandom(out, s.length);
      out << YAML::Key << "offset" << YAML::Value;
      EmitRandom(out, s.offset);
      out << YAML::EndMap;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
}

}  // namespace

std::string ScenarioToYaml(const Scenario& s) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << s.name;
  out << YAML::Key << "description" << YAML::Value << s.description;
  out << YAML::Key << "ts" << YAML::Value << s.ts;
  out << YAML::Key << "steps" << YAML::Value << s.steps;
  out << YAML::Key << "safety_radius" << YAML::Value;
  if (s.safety_radius > 0.0)
    out << s.safety_radius;
  else
    out << "auto";
  out << YAML::Key << "observation_noise_std" << YAML::Value
      << s.observation_noise_std;
  out << YAML::Key << "ego" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "start" << YAML::Value;
  EmitPoint(out, s.ego.start.head<2>());
  out << YAML::Key << "heading_deg" << YAML::Value << s.ego.path.heading_deg;
  out << YAML::Key << "speed" << YAML::Value << s.ego.start[kV];
  out << YAML::Key << "length" << YAML::Value << s.ego.length;
  out << YAML::Key << "width" << YAML::Value << s.ego.width;
  out << YAML::Key << "reference" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "speed" << YAML::Value << s.ego.reference_speed;
  out << YAML::Key << "spacing" << YAML::Value << s.ego.waypoint_spacing;
  EmitRoute(out, s.ego.path);
  out << YAML::EndMap << YAML::EndMap;
  out << YAML::Key << "road" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "lateral_limits" << YAML::Value << YAML::Flow
      << YAML::BeginSeq << s.road.right_limit << s.road.left_limit
      << YAML::EndSeq;
  if (!s.road.lines.empty()) {
    out << YAML::Key << "lines" << YAML::Value << YAML::BeginSeq;
    for (const auto& line : s.road.lines) {
      out << YAML::Flow << YAML::BeginSeq;
      for (const Point2& p : line) EmitPoint(out, p);
      out << YAML::EndSeq;
    }
    out << YAML::EndSeq;
  }
  out << YAML::EndMap;
  out << YAML::Key << "agents" << YAML::Value << YAML::BeginSeq;
  for (const AgentSpec& a : s.agents) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << a.name;
    out << YAML::Key << "kind" << YAML::Value << a.kind;
    out << YAML::Key << "length" << YAML::Value << a.length;
    out << YAML::Key << "width" << YAML::Value << a.width;
    out << YAML::Key << "start" << YAML::Value;
    EmitPoint(out, a.route.start);
    out << YAML::Key << "heading_deg" << YAML::Value << a.route.heading_deg;
    EmitRoute(out, a.route);
    out << YAML::Key << "speed" << YAML::Value;
    EmitRandom(out, a.speed);
    out << YAML::Key << "speed_noise" << YAML::Value << YAML::Flow
        << YAML::BeginMap << YAML::Key << "std" << YAML::Value
        << a.speed_noise_std << YAML::Key << "tau" << YAML::Value
        << a.speed_noise_tau << YAML::EndMap;
    if (!a.speed_windows.empty()) {
      out << YAML::Key << "speed_windows" << YAML::Value << YAML::BeginSeq;
      for (const SpeedWindow& w : a.speed_windows) {
        out << YAML::Flow << YAML::BeginMap << YAML::Key << "from"
            << YAML::Value << w.from << YAML::Key << "to" << YAML::Value << w.to
            << YAML::Key << "speed" << YAML::Value << w.speed << YAML::EndMap;
      }
      out << YAML::EndSeq;
    }
    out << YAML::Key << "start_time" << YAML::Value;
    EmitRandom(out, a.start_time);
    out << YAML::Key << "start_offset" << YAML::Value;
    EmitRandom(out, a.start_offset);
    out << YAML::Key << "accel_limit" << YAML::Value << a.accel_limit;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace riskmpc
