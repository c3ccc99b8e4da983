#include "ablation_runner.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "riskmpc/core/scenario.h"
#include "riskmpc/propagation/propagator.h"
#include "riskmpc/risk/risk_measure.h"
#include "riskmpc/solvers/methods.h"
#include "riskmpc/solvers/nlp_solver.h"

namespace riskmpc {
namespace {

using Json = nlohmann::ordered_json;

constexpr const char* kShardFormat = "riskmpc-ablation-shard";
constexpr int kShardVersion = 1;
constexpr int kMaxJobs = 1024;

std::string Quoted(const std::string& s) { return "'" + s + "'"; }

bool ParseInt64(const std::string& flag, const std::string& text,
                long long* value, std::string* error) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE) {
    *error = "--" + flag + ": expected an integer, got " + Quoted(text);
    return false;
  }
  *value = v;
  return true;
}

bool ParseIntFlag(const std::string& flag, const std::string& text, int* value,
                  std::string* error) {
  long long v = 0;
  if (!ParseInt64(flag, text, &v, error)) return false;
  if (v < -1000000000LL || v > 1000000000LL) {
    *error = "--" + flag + ": value " + Quoted(text) + " is out of range";
    return false;
  }
  *value = static_cast<int>(v);
  return true;
}

// A finite or infinite number; the range is checked by IsValid, as for the
// integer flags.
bool ParseDoubleFlag(const std::string& flag, const std::string& text,
                     double* value, std::string* error) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno != 0) {
    *error = "--" + flag + " must be a number, got " + Quoted(text);
    return false;
  }
  *value = v;
  return true;
}

std::vector<std::string> SplitList(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::string current;
  for (char c : text) {
    if (c == sep) {
      parts.push_back(current);
      current.clear();
    } else {
      current.push_back(c);
    }
  }
  parts.push_back(current);
  for (std::string& p : parts) {
    const size_t b = p.find_first_not_of(" \t");
    const size_t e = p.find_last_not_of(" \t");
    p = b == std::string::npos ? std::string() : p.substr(b, e - b + 1);
  }
  return parts;
}

std::string Join(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i) s += ", ";
    s += names[i];
  }
  return s;
}

uint64_t Fingerprint(const std::string& text) {
  // FNV-1a, 64 bit: enough to tell two scenario files apart.
  uint64_t h = 14695981039346656037ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

// Finite numbers as numbers, anything else as null (JSON has no inf/NaN).
Json Number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json StatsJson(const SampleStats& s, bool with_quantiles, bool zero) {
  Json j = Json::object();
  auto value = [&](double v) {
    if (zero) return Json(0.0);
    return s.count > 0 ? Number(v) : Json(nullptr);
  };
  j["mean"] = value(s.mean);
  j["std"] = value(s.std);
  if (with_quantiles) {
    j["median"] = value(s.median);
    j["p95"] = value(s.p95);
    j["max"] = value(s.max);
  }
  return j;
}

double MeanOf(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double sum = 0.0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

Json RecordJson(const RunRecord& r, bool timing, bool full_times) {
  Json j = Json::object();
  j["job"] = r.job;
  j["method"] = r.method;
  j["propagation"] = r.propagation;
  j["risk"] = r.risk;
  j["solver"] = r.solver;
  j["seed"] = r.seed;
  j["ok"] = r.ok;
  if (!r.ok) j["error"] = r.error;
  const RunMetrics& m = r.metrics;
  j["steps"] = m.steps;
  j["total_cost"] = Number(m.total_cost);
  j["collided"] = m.collided;
  j["collision_time"] = Number(m.collision_time);
  j["max_safety_loss"] = Number(m.max_safety_loss);
  j["min_distance"] = Number(m.min_distance);
  j["lane_violation_steps"] = m.lane_violation_steps;
  j["max_lane_violation"] = Number(m.max_lane_violation);
  j["progress"] = Number(m.progress);
  j["fallback_stages"] = m.fallback_stages;
  j["infeasible_stages"] = m.infeasible_stages;
  j["replaced_controls"] = m.replaced_controls;
  j["max_violation"] = Number(m.max_violation);
  if (full_times) {
    Json times = Json::array();
    for (double t : m.stage_time_ms) times.push_back(timing ? t : 0.0);
    j["stage_time_ms"] = std::move(times);
  } else {
    double max_ms = 0.0;
    for (double t : m.stage_time_ms) max_ms = std::max(max_ms, t);
    j["stage_time_ms_mean"] = timing ? MeanOf(m.stage_time_ms) : 0.0;
    j["stage_time_ms_max"] = timing ? max_ms : 0.0;
  }
  return j;
}

// Reads a number that the writer may have stored as null (non-finite).
double GetDouble(const Json& j, const char* key, double if_null) {
  const Json& v = j.at(key);
  return v.is_null() ? if_null : v.get<double>();
}

// Reads an integer field, rejecting floats and out-of-range values (a cast
// from such a double is undefined behaviour).
template <typename T>
T GetInteger(const Json& j, const char* key) {
  const Json& v = j.at(key);
  const bool ok =
      v.is_number_unsigned()
          ? v.get<uint64_t>() <=
                static_cast<uint64_t>(std::numeric_limits<T>::max())
          : v.is_number_integer() && std::numeric_limits<T>::is_signed &&
                v.get<int64_t>() >=
                    static_cast<int64_t>(std::numeric_limits<T>::min()) &&
                v.get<int64_t>() <=
                    static_cast<int64_t>(std::numeric_limits<T>::max());
  if (!ok) {
    throw std::runtime_error(std::string("key \"") + key +
                             "\": expected an integer in range, got " +
                             v.dump());
  }
  return v.get<T>();
}

RunRecord RecordFromJson(const Json& j) {
  RunRecord r;
  r.job = GetInteger<int>(j, "job");
  r.method = j.at("method").get<std::string>();
  r.propagation = j.at("propagation").get<std::string>();
  r.risk = j.at("risk").get<std::string>();
  r.solver = j.at("solver").get<std::string>();
  r.seed = GetInteger<uint64_t>(j, "seed");
  r.ok = j.at("ok").get<bool>();
  if (!r.ok) r.error = j.at("error").get<std::string>();
  RunMetrics& m = r.metrics;
  m.seed = r.seed;
  m.steps = GetInteger<int>(j, "steps");
  m.total_cost = GetDouble(j, "total_cost", NAN);
  m.collided = j.at("collided").get<bool>();
  m.collision_time = GetDouble(j, "collision_time", -1.0);
  m.max_safety_loss = GetDouble(j, "max_safety_loss", NAN);
  m.min_distance = GetDouble(j, "min_distance", NAN);
  m.lane_violation_steps = GetInteger<int>(j, "lane_violation_steps");
  m.max_lane_violation = GetDouble(j, "max_lane_violation", NAN);
  m.progress = GetDouble(j, "progress", NAN);
  m.fallback_stages = GetInteger<int>(j, "fallback_stages");
  m.infeasible_stages = GetInteger<int>(j, "infeasible_stages");
  m.replaced_controls = GetInteger<int>(j, "replaced_controls");
  m.max_violation = GetDouble(j, "max_violation", NAN);
  m.stage_time_ms = j.at("stage_time_ms").get<std::vector<double>>();
  return r;
}

std::string Fixed(double v, int precision) {
  if (!std::isfinite(v))
    return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", precision, v);
  return buf;
}

std::string Sci(double v) {
  if (!std::isfinite(v)) return Fixed(v, 0);
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.2e", v);
  return buf;
}

std::string MeanStd(const SampleStats& s, int precision) {
  if (s.count == 0) return "-";
  return Fixed(s.mean, precision) + " ± " + Fixed(s.std, precision);
}

std::string Dash(const std::string& s) { return s.empty() ? "-" : s; }

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

std::string CsvNumber(double v, bool present = true) {
  if (!present || !std::isfinite(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.10g", v);
  return buf;
}

std::string FormatDuration(double seconds) {
  const long long s =
      static_cast<long long>(std::llround(std::max(0.0, seconds)));
  char buf[64];
  if (s >= 3600) {
    std::snprintf(buf, sizeof(buf), "%lldh%02lldm%02llds", s / 3600,
                  (s / 60) % 60, s % 60);
  } else if (s >= 60) {
    std::snprintf(buf, sizeof(buf), "%lldm%02llds", s / 60, s % 60);
  } else {
    std::snprintf(buf, sizeof(buf), "%llds", s);
  }
  return buf;
}

bool WriteText(const std::string& path, const std::string& text,
               std::ostream& out, std::string* error) {
  if (path.empty()) {
    out << text;
    out.flush();
    return true;
  }
  std::ofstream file(path, std::ios::binary);
  if (!file) {
    *error = "--output: cannot write " + Quoted(path);
    return false;
  }
  file << text;
  file.close();
  if (!file) {
    *error = "--output: error while writing " + Quoted(path);
    return false;
  }
  return true;
}

// The Ceres settings in a report's JSON and shard configuration.
void CeresToJson(const CeresSettings& ceres, Json* j) {
  (*j)["ceres_line_search"] = ceres.line_search;
  (*j)["ceres_line_search_interpolation"] = ceres.line_search_interpolation;
  (*j)["ceres_trust_region"] = ceres.trust_region;
  (*j)["ceres_linear_solver"] = ceres.linear_solver;
}

// The run's settings, in the order of the report and of the shard
// configuration (both write them, and a merge compares the latter).
void RunSettingsToJson(const AblationReport& report, Json* j) {
  (*j)["steps"] = report.steps;
  (*j)["stop_on_collision"] = report.stop_on_collision;
  const MethodSettings& m = report.method_settings;
  (*j)["min_lengthscale"] = m.min_lengthscale;
  (*j)["ego_features"] = m.ego_features;
  (*j)["obstacle_features"] = m.obstacle_features;
  (*j)["epsilon"] = m.epsilon;
  (*j)["theta"] = m.theta;
  CeresToJson(m.ceres, j);
  (*j)["sqp_qp_solver"] = m.sqp_qp_solver;
  (*j)["shift_multipliers"] = m.shift_multipliers;
  (*j)["fit_delay"] = m.fit_delay;
  (*j)["refit_every"] = m.refit_every;
  (*j)["refit_models"] = m.refit_models;
}

// The defaults for keys that files written before them do not have.
CeresSettings CeresFromJson(const Json& j) {
  const CeresSettings defaults;
  CeresSettings ceres;
  ceres.line_search = j.value("ceres_line_search", defaults.line_search);
  ceres.line_search_interpolation = j.value("ceres_line_search_interpolation",
                                            defaults.line_search_interpolation);
  ceres.trust_region = j.value("ceres_trust_region", defaults.trust_region);
  ceres.linear_solver = j.value("ceres_linear_solver", defaults.linear_solver);
  return ceres;
}

// The method settings of a shard configuration; files written before a key
// existed ran with the value given here.
MethodSettings MethodSettingsFromJson(const Json& c) {
  const MethodSettings defaults;
  MethodSettings m;
  m.min_lengthscale = c.value("min_lengthscale", defaults.min_lengthscale);
  m.ego_features = c.value("ego_features", defaults.ego_features);
  m.obstacle_features =
      c.value("obstacle_features", defaults.obstacle_features);
  m.epsilon = c.value("epsilon", defaults.epsilon);
  m.theta = c.value("theta", defaults.theta);
  m.ceres = CeresFromJson(c);
  // sqp's QPs were solved by the interior-point method before the key.
  m.sqp_qp_solver = c.value("sqp_qp_solver", "interior_point");
  m.shift_multipliers =
      c.value("shift_multipliers", defaults.shift_multipliers);
  m.fit_delay = c.value("fit_delay", defaults.fit_delay);
  m.refit_every = c.value("refit_every", defaults.refit_every);
  m.refit_models = c.value("refit_models", defaults.refit_models);
  return m;
}

// What a table's header says of settings other than the presets'.
std::string DescribeCeres(const CeresSettings& ceres) {
  const CeresSettings defaults;
  std::string text;
  if (!ceres.line_search) {
    text += ", Ceres' projected line search off";
  } else if (ceres.line_search_interpolation !=
             defaults.line_search_interpolation) {
    text += ", Ceres' line search with " + ceres.line_search_interpolation +
            " interpolation";
  }
  if (ceres.trust_region != defaults.trust_region) {
    text += ", Ceres' trust region " + ceres.trust_region;
  }
  if (ceres.linear_solver != defaults.linear_solver) {
    text += ", Ceres' linear solver " + ceres.linear_solver;
  }
  return text;
}

// The settings that differ from the presets', for the table's heading.
std::string DescribeMethodSettings(const MethodSettings& m) {
  const MethodSettings defaults;
  std::ostringstream os;
  if (m.min_lengthscale > 0.0) {
    os << ", GP lengthscales >= " << m.min_lengthscale;
  }
  if (m.ego_features != defaults.ego_features) {
    os << ", ego GP features " << m.ego_features;
  }
  if (m.obstacle_features != defaults.obstacle_features) {
    os << ", obstacle GP features " << m.obstacle_features;
  }
  if (m.epsilon != defaults.epsilon) os << ", epsilon " << m.epsilon;
  if (m.theta != defaults.theta) os << ", theta " << m.theta;
  os << DescribeCeres(m.ceres);
  if (m.sqp_qp_solver != defaults.sqp_qp_solver) {
    os << ", sqp's QP solver " << m.sqp_qp_solver;
  }
  if (m.shift_multipliers) os << ", multipliers shifted by one stage";
  if (m.fit_delay > 0) {
    os << ", hyperparameter fits in the background, taken up " << m.fit_delay
       << " stages on";
  }
  if (m.refit_every > 0) {
    os << ", hyperparameters refitted every " << m.refit_every << " stages";
    if (m.refit_models != defaults.refit_models) {
      os << " (the " << m.refit_models << " only)";
    }
  }
  return os.str();
}

}  // namespace

bool AblationOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (help || list) return true;
  if (sharded() && merging())
    return fail("--shard and --merge exclude each other");
  if (sharded() || shard_count != 0) {
    if (shard_count < 1) {
      return fail("--shard: the count N of I/N must be >= 1, got " +
                  std::to_string(shard_count));
    }
    if (shard_index < 0 || shard_index >= shard_count) {
      return fail("--shard: the index I of I/N must be in 0.." +
                  std::to_string(shard_count - 1) + ", got " +
                  std::to_string(shard_index));
    }
  }
  if (merging()) {
    for (const std::string& f : merge_files) {
      if (f.empty()) return fail("--merge: empty file name");
    }
    return true;  // the configuration comes from the shard files
  }
  if (scenario.empty()) return fail("--scenario: empty name");
  if (methods.empty()) return fail("--methods: no method given");
  std::set<std::string> seen;
  for (const std::string& m : methods) {
    if (m.empty()) return fail("--methods: empty entry in the list");
    if (!seen.insert(m).second)
      return fail("--methods: " + Quoted(m) + " is listed twice");
  }
  if (seeds < 1)
    return fail("--seeds must be >= 1, got " + std::to_string(seeds));
  if (first_seed > UINT64_MAX - static_cast<uint64_t>(seeds)) {
    return fail("--first_seed: " + std::to_string(first_seed) +
                " + --seeds overflows");
  }
  if (jobs < 1 || jobs > kMaxJobs) {
    return fail("--jobs must be in 1.." + std::to_string(kMaxJobs) + ", got " +
                std::to_string(jobs));
  }
  // Each field's message begins with its name, which is also its flag's
  // (the Ceres settings are named "ceres").
  std::string why;
  if (!method_settings.IsValid(&why)) return fail("--" + why);
  if (steps != -1 && steps < 1) {
    return fail("--steps must be >= 1 (or -1 for the scenario's), got " +
                std::to_string(steps));
  }
  return true;
}

bool ParseAblationFlags(const std::vector<std::string>& args,
                        AblationOptions* options, std::string* error) {
  std::string local_error;
  std::string* err = error ? error : &local_error;
  AblationOptions o;
  static const std::set<std::string> kValued = {
      "scenario",
      "methods",
      "seeds",
      "first_seed",
      "jobs",
      "steps",
      "format",
      "output",
      "trajectories",
      "shard",
      "min_lengthscale",
      "ego_features",
      "obstacle_features",
      "epsilon",
      "theta",
      "ceres_line_search_interpolation",
      "ceres_trust_region",
      "ceres_linear_solver",
      "sqp_qp_solver",
      "fit_delay",
      "refit_every",
      "refit_models"};
  // The Ceres settings named by string, each flag with its field.
  static const std::map<std::string, std::string CeresSettings::*> kCeresNames =
      {{"ceres_line_search_interpolation",
        &CeresSettings::line_search_interpolation},
       {"ceres_trust_region", &CeresSettings::trust_region},
       {"ceres_linear_solver", &CeresSettings::linear_solver}};
  static const std::set<std::string> kBoolean = {"list",
                                                 "help",
                                                 "no_timing",
                                                 "quiet",
                                                 "stop_on_collision",
                                                 "no_ceres_line_search",
                                                 "shift_multipliers"};
  bool in_merge = false;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "-h") {
      o.help = true;
      continue;
    }
    if (arg.rfind("--", 0) != 0) {
      if (in_merge) {
        o.merge_files.push_back(arg);
        continue;
      }
      *err = "unexpected argument " + Quoted(arg) +
             " (flags start with --; shard files follow --merge)";
      return false;
    }
    in_merge = false;
    std::string name = arg.substr(2);
    std::string value;
    bool has_value = false;
    const size_t eq = name.find('=');
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    if (name == "merge") {
      if (has_value) {
        if (value.empty()) {
          *err = "--merge: empty file name";
          return false;
        }
        o.merge_files.push_back(value);
      }
      in_merge = true;
      continue;
    }
    if (kBoolean.count(name)) {
      if (has_value) {
        *err = "--" + name + " takes no value, got " + Quoted(value);
        return false;
      }
      if (name == "list") o.list = true;
      if (name == "help") o.help = true;
      if (name == "no_timing") o.timing = false;
      if (name == "quiet") o.quiet = true;
      if (name == "stop_on_collision") o.stop_on_collision = true;
      if (name == "no_ceres_line_search")
        o.method_settings.ceres.line_search = false;
      if (name == "shift_multipliers")
        o.method_settings.shift_multipliers = true;
      continue;
    }
    if (!kValued.count(name)) {
      *err = "unknown flag " + Quoted("--" + name);
      return false;
    }
    if (!has_value) {
      if (i + 1 >= args.size()) {
        *err = "--" + name + " needs a value";
        return false;
      }
      value = args[++i];
    }
    if (name == "scenario") {
      if (value.empty()) {
        *err = "--scenario: empty name";
        return false;
      }
      o.scenario = value;
    } else if (name == "methods") {
      o.methods = SplitList(value, ',');
    } else if (name == "seeds") {
      if (!ParseIntFlag(name, value, &o.seeds, err)) return false;
    } else if (name == "first_seed") {
      long long v = 0;
      if (!ParseInt64(name, value, &v, err)) return false;
      if (v < 0) {
        *err = "--first_seed must be >= 0, got " + Quoted(value);
        return false;
      }
      o.first_seed = static_cast<uint64_t>(v);
    } else if (name == "jobs") {
      if (!ParseIntFlag(name, value, &o.jobs, err)) return false;
    } else if (name == "steps") {
      if (!ParseIntFlag(name, value, &o.steps, err)) return false;
    } else if (name == "fit_delay") {
      if (!ParseIntFlag(name, value, &o.method_settings.fit_delay, err))
        return false;
    } else if (name == "refit_every") {
      if (!ParseIntFlag(name, value, &o.method_settings.refit_every, err))
        return false;
    } else if (name == "min_lengthscale") {
      if (!ParseDoubleFlag(name, value, &o.method_settings.min_lengthscale,
                           err))
        return false;
    } else if (name == "refit_models") {
      o.method_settings.refit_models = value;
    } else if (name == "ego_features" || name == "obstacle_features") {
      // Checked with the other settings (MethodSettings::IsValid, whose
      // message names the field) before any job starts.
      (name == "ego_features" ? o.method_settings.ego_features
                              : o.method_settings.obstacle_features) = value;
    } else if (name == "epsilon") {
      if (!ParseDoubleFlag(name, value, &o.method_settings.epsilon, err))
        return false;
    } else if (name == "theta") {
      if (!ParseDoubleFlag(name, value, &o.method_settings.theta, err))
        return false;
    } else if (kCeresNames.count(name)) {
      // The solver options know the names; checked here so that a bad value
      // stops the run before any job starts.
      CeresSettings ceres = o.method_settings.ceres;
      ceres.*kCeresNames.at(name) = value;
      std::string why;
      if (!ceres.IsValid(&why)) {
        *err = "--" + name + ": " + why;
        return false;
      }
      o.method_settings.ceres = ceres;
    } else if (name == "sqp_qp_solver") {
      // Checked with the other method settings by IsValid below, whose
      // message names the flag.
      o.method_settings.sqp_qp_solver = value;
    } else if (name == "format") {
      if (value == "markdown" || value == "md") {
        o.format = AblationFormat::kMarkdown;
      } else if (value == "json") {
        o.format = AblationFormat::kJson;
      } else if (value == "csv") {
        o.format = AblationFormat::kCsv;
      } else {
        *err = "--format must be markdown, json or csv, got " + Quoted(value);
        return false;
      }
    } else if (name == "output") {
      if (value.empty()) {
        *err = "--output: empty file name";
        return false;
      }
      o.output = value;
    } else if (name == "trajectories") {
      if (value.empty()) {
        *err = "--trajectories: empty directory name";
        return false;
      }
      o.trajectories = value;
    } else if (name == "shard") {
      const size_t slash = value.find('/');
      if (slash == std::string::npos) {
        *err = "--shard must be I/N, got " + Quoted(value);
        return false;
      }
      if (!ParseIntFlag(name, value.substr(0, slash), &o.shard_index, err) ||
          !ParseIntFlag(name, value.substr(slash + 1), &o.shard_count, err)) {
        *err =
            "--shard must be I/N with integers I and N, got " + Quoted(value);
        return false;
      }
      if (o.shard_count < 1 || o.shard_index < 0 ||
          o.shard_index >= o.shard_count) {
        *err = "--shard=" + value + ": need N >= 1 and 0 <= I < N";
        return false;
      }
    }
  }
  if (in_merge && o.merge_files.empty()) {
    *err = "--merge needs at least one shard file";
    return false;
  }
  if (!o.IsValid(err)) return false;
  *options = std::move(o);
  return true;
}

std::string AblationUsage() {
  return R"(Usage: ablation [flags]
       ablation --shard=I/N [flags] --output=shard_I.json
       ablation --merge FILE... [--format=...] [--output=FILE]

Runs the closed loop of every method for every seed on one scenario and
prints per-method statistics in the style of the paper's Table I.

  --scenario=NAME|FILE.yaml  shipped scenario or scenario file
                             (default intersection_left_turn)
  --methods=LIST             comma-separated presets or propagation/risk/solver
                             (default vanilla-mpc,mean-mpc,cvar-mpc,dr-ut-mpc)
  --seeds=N                  seeds per method (default 20)
  --first_seed=K             first seed (default 0)
  --jobs=N                   runs in parallel threads (default 1); results do
                             not depend on N
  --steps=N                  closed-loop steps (default: the scenario's)
  --stop_on_collision        end a run at its first collision
  --min_lengthscale=X        floor on the learned GPs' lengthscales
                             (standardised units; default 0: none)
  --ego_features=NAME        feature map of the ego residual GP (default
                             identity, the paper's [x, y, phi, v, a, delta];
                             ego_position_free, ego_heading_trig: a study)
  --obstacle_features=NAME   feature map of the obstacle GPs (default
                             obstacle_xyv, the paper's [x, y, v];
                             obstacle_heading_trig: a study)
  --epsilon=X                the risk measures' confidence level, in (0, 1)
                             (default 0.95, the presets'; a study)
  --theta=X                  the Wasserstein radius of the DR measures, >= 0
                             (default 0.1, the presets'; a study)
  --no_ceres_line_search     ceres_al and ceres_penalty without Ceres'
                             projected line search (a study; the presets
                             keep it)
  --ceres_line_search_interpolation=cubic|quadratic|bisection
                             how that line search backtracks (default
                             cubic, the presets'; the others need no
                             Jacobian at a rejected candidate: a study)
  --ceres_trust_region=levenberg_marquardt|dogleg
                             Ceres' trust region (default
                             levenberg_marquardt, the presets'; a study)
  --ceres_linear_solver=dense_qr|dense_normal_cholesky
                             how Ceres solves for the trust-region step
                             (default dense_qr, the presets'; a study)
  --sqp_qp_solver=dual_active_set|dual_active_set_cold|interior_point
                             sqp's QP solver (default dual_active_set, the
                             presets', each QP warm-started from the one
                             before; dual_active_set_cold, every QP from
                             scratch, and interior_point alone: studies)
  --shift_multipliers        carry each solve's multipliers to the next one
                             shifted by one stage, as the plan is (the
                             presets keep them at their index: a study)
  --fit_delay=D              run each GP hyperparameter fit on a thread of
                             its own and take it up D stages after it
                             starts, the nominal MPC driving until the first
                             (default 0, the presets': the fit runs within
                             its stage; a study)
  --refit_every=R            refit the GP hyperparameters every R stages
                             after the first fit (default 0, the presets'
                             and the paper's: one fit; R > --fit_delay; a
                             study)
  --refit_models=all|ego|obstacles
                             which models those refits learn anew (default
                             all; the others keep their first fit: a study)
  --format=markdown|json|csv output format (default markdown)
  --output=FILE              write to FILE (default standard output)
  --trajectories=DIR         per-run JSON lines logs DIR/<method>_seed<k>.jsonl
                             ('/' in method names becomes '+')
  --no_timing                write timing fields as 0 (byte-comparable output)
  --quiet                    no progress lines on standard error (failed
                             runs are still reported there)
  --shard=I/N                run the jobs with index % N == I and write their
                             raw per-run records (JSON) for --merge
  --merge FILE...            merge shard files into the table of one run
  --list                     print registered propagators, risk measures,
                             solvers, presets and scenarios
  --help                     this text

Exit codes: 0 success; 1 some runs failed (what completed is written and the
errors are listed); 2 bad flags, unknown names, bad shard files.
)";
}

std::string AblationListing() {
  std::ostringstream os;
  auto names = [](const std::vector<std::string>& v) {
    return v.empty() ? std::string("(none registered)") : Join(v);
  };
  os << "propagators: " << names(PropagatorNames()) << "\n";
  os << "risk measures: " << names(RiskMeasureNames()) << "\n";
  os << "solvers: " << names(NlpSolverNames()) << "\n";
  os << "presets: " << names(PresetNames()) << "\n";
  os << "scenarios: " << names(ShippedScenarioNames()) << "\n";
  return os.str();
}

std::vector<AblationJob> MakeJobs(const AblationOptions& options) {
  std::vector<AblationJob> jobs;
  jobs.reserve(options.methods.size() * std::max(0, options.seeds));
  for (size_t m = 0; m < options.methods.size(); ++m) {
    for (int s = 0; s < options.seeds; ++s) {
      AblationJob job;
      job.index = static_cast<int>(jobs.size());
      job.method_index = static_cast<int>(m);
      job.method = options.methods[m];
      job.seed = options.first_seed + static_cast<uint64_t>(s);
      jobs.push_back(job);
    }
  }
  return jobs;
}

std::vector<AblationJob> ShardJobs(const std::vector<AblationJob>& jobs,
                                   int shard_index, int shard_count) {
  std::vector<AblationJob> out;
  if (shard_count < 1) return out;
  for (const AblationJob& job : jobs) {
    if (job.index % shard_count == shard_index) out.push_back(job);
  }
  return out;
}

std::string TrajectoryFileName(const std::string& method, uint64_t seed) {
  std::string name = method;
  std::replace(name.begin(), name.end(), '/', '+');
  return name + "_seed" + std::to_string(seed) + ".jsonl";
}

namespace {

std::unique_ptr<Controller> CreateMethodController(const AblationJob& job,
                                                   const RunSettings& settings,
                                                   RunRecord* record,
                                                   std::string* error) {
  MethodSpec spec;
  if (!ParseMethod(job.method, &spec, error)) return nullptr;
  spec.settings = settings.method_settings;
  record->propagation = spec.propagation;
  record->risk = spec.risk;
  record->solver = spec.solver;
  return CreateController(spec, error);
}

RunRecord RunOneJobOrThrow(const Scenario& scenario, const AblationJob& job,
                           const RunSettings& settings) {
  RunRecord record;
  record.job = job.index;
  record.method = job.method;
  record.seed = job.seed;
  record.metrics.seed = job.seed;
  std::string error;
  // Each job gets its own controller: controllers keep state across stages
  // (warm starts, learned models) and are not shared between threads.
  std::unique_ptr<Controller> controller =
      settings.controller_factory
          ? settings.controller_factory(job, &record, &error)
          : CreateMethodController(job, settings, &record, &error);
  if (!controller) {
    record.error = error.empty() ? "no controller created" : error;
    return record;
  }
  RunOptions run;
  run.seed = job.seed;
  run.steps = settings.steps;
  run.stop_on_collision = settings.stop_on_collision;
  if (!settings.trajectories.empty()) {
    run.trajectory_path = (std::filesystem::path(settings.trajectories) /
                           TrajectoryFileName(job.method, job.seed))
                              .string();
  }
  if (!RunClosedLoop(scenario, controller.get(), run, &record.metrics,
                     &error)) {
    record.error = error.empty() ? "run failed" : error;
    record.metrics = RunMetrics();
    record.metrics.seed = job.seed;
    return record;
  }
  record.ok = true;
  return record;
}

RunRecord RunOneJob(const Scenario& scenario, const AblationJob& job,
                    const RunSettings& settings) {
  // A controller that throws fails its own run, not the whole ablation.
  std::string what;
  try {
    return RunOneJobOrThrow(scenario, job, settings);
  } catch (const std::exception& e) {
    what = std::string("exception: ") + e.what();
  } catch (...) {
    what = "unknown exception";
  }
  RunRecord record;
  record.job = job.index;
  record.method = job.method;
  record.seed = job.seed;
  record.metrics.seed = job.seed;
  record.error = what;
  return record;
}

}  // namespace

std::vector<RunRecord> RunJobs(
    const Scenario& scenario, const std::vector<AblationJob>& jobs,
    const RunSettings& settings, int threads,
    const std::function<void(const RunRecord&)>& on_done) {
  std::vector<RunRecord> records(jobs.size());
  std::atomic<size_t> next{0};
  std::mutex done_mutex;
  auto worker = [&]() {
    for (size_t i = next.fetch_add(1); i < jobs.size(); i = next.fetch_add(1)) {
      RunRecord r = RunOneJob(scenario, jobs[i], settings);
      std::lock_guard<std::mutex> lock(done_mutex);
      records[i] = std::move(r);
      if (on_done) on_done(records[i]);
    }
  };
  const int n =
      std::max(1, std::min<int>(threads, static_cast<int>(jobs.size())));
  if (n == 1) {
    worker();
    return records;
  }
  std::vector<std::thread> pool;
  pool.reserve(n);
  for (int t = 0; t < n; ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  return records;
}

double SortedQuantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  q = std::clamp(q, 0.0, 1.0);
  const double h = q * static_cast<double>(sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(h));
  if (lo + 1 >= sorted.size()) return sorted.back();
  return sorted[lo] +
         (h - static_cast<double>(lo)) * (sorted[lo + 1] - sorted[lo]);
}

SampleStats ComputeSampleStats(std::vector<double> values) {
  SampleStats s;
  s.count = static_cast<int>(values.size());
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(values.size());
  if (values.size() > 1) {
    // Two passes: the sum of squared deviations does not cancel.
    double ss = 0.0;
    for (double v : values) ss += (v - s.mean) * (v - s.mean);
    s.std = std::sqrt(ss / static_cast<double>(values.size() - 1));
  }
  s.median = SortedQuantile(values, 0.5);
  s.p95 = SortedQuantile(values, 0.95);
  s.min = values.front();
  s.max = values.back();
  return s;
}

std::vector<MethodSummary> Summarize(const std::vector<std::string>& methods,
                                     const std::vector<RunRecord>& records) {
  std::vector<MethodSummary> out;
  out.reserve(methods.size());
  for (const std::string& method : methods) {
    MethodSummary s;
    s.method = method;
    std::vector<double> cost, cost_ok, times, run_times, loss, distance,
        progress;
    bool named = false;
    for (const RunRecord& r : records) {
      if (r.method != method) continue;
      if (!named && (r.ok || !r.propagation.empty())) {
        s.propagation = r.propagation;
        s.risk = r.risk;
        s.solver = r.solver;
        named = true;
      }
      if (!r.ok) {
        ++s.failed_runs;
        s.errors.push_back("seed " + std::to_string(r.seed) + ": " + r.error);
        continue;
      }
      const RunMetrics& m = r.metrics;
      ++s.runs;
      cost.push_back(m.total_cost);
      if (m.collided) {
        ++s.collisions;
      } else {
        cost_ok.push_back(m.total_cost);
      }
      times.insert(times.end(), m.stage_time_ms.begin(), m.stage_time_ms.end());
      if (!m.stage_time_ms.empty())
        run_times.push_back(MeanOf(m.stage_time_ms));
      loss.push_back(m.max_safety_loss);
      distance.push_back(m.min_distance);
      progress.push_back(m.progress);
      s.fallback_stages += m.fallback_stages;
      s.infeasible_stages += m.infeasible_stages;
      s.replaced_controls += m.replaced_controls;
      s.lane_violation_steps += m.lane_violation_steps;
      s.max_violation = std::max(s.max_violation, m.max_violation);
    }
    s.total_cost = ComputeSampleStats(std::move(cost));
    s.total_cost_no_collision = ComputeSampleStats(std::move(cost_ok));
    s.stage_time_ms = ComputeSampleStats(std::move(times));
    s.run_stage_time_ms = ComputeSampleStats(std::move(run_times));
    s.max_safety_loss = ComputeSampleStats(std::move(loss));
    s.min_distance = ComputeSampleStats(std::move(distance));
    s.progress = ComputeSampleStats(std::move(progress));
    out.push_back(std::move(s));
  }
  return out;
}

std::string ReportToJson(const AblationReport& report, bool timing) {
  Json j = Json::object();
  j["scenario"] = report.scenario;
  j["seeds"] = report.seeds;
  RunSettingsToJson(report, &j);
  j["timing"] = timing;
  Json results = Json::array();
  for (const MethodSummary& s : report.results) {
    Json r = Json::object();
    r["method"] = s.method;
    r["propagation"] = s.propagation;
    r["risk"] = s.risk;
    r["solver"] = s.solver;
    r["runs"] = s.runs;
    r["collisions"] = s.collisions;
    r["total_cost"] = StatsJson(s.total_cost, false, false);
    r["stage_time_ms"] = StatsJson(s.stage_time_ms, true, !timing);
    r["max_safety_loss"] = StatsJson(s.max_safety_loss, false, false);
    r["min_distance"] = StatsJson(s.min_distance, false, false);
    r["fallback_stages"] = s.fallback_stages;
    r["max_violation"] = Number(s.max_violation);
    r["failed_runs"] = s.failed_runs;
    r["errors"] = s.errors;
    Json no_collision = StatsJson(s.total_cost_no_collision, false, false);
    no_collision["runs"] = s.total_cost_no_collision.count;
    r["total_cost_no_collision"] = std::move(no_collision);
    r["infeasible_stages"] = s.infeasible_stages;
    r["replaced_controls"] = s.replaced_controls;
    r["lane_violation_steps"] = s.lane_violation_steps;
    r["progress"] = StatsJson(s.progress, false, false);
    r["run_mean_stage_time_ms"] =
        StatsJson(s.run_stage_time_ms, false, !timing);
    Json detail = Json::array();
    for (const RunRecord& rec : report.records) {
      if (rec.method == s.method)
        detail.push_back(RecordJson(rec, timing, false));
    }
    r["runs_detail"] = std::move(detail);
    results.push_back(std::move(r));
  }
  j["results"] = std::move(results);
  return j.dump(2) + "\n";
}

std::string ReportToMarkdown(const AblationReport& report, bool timing) {
  std::ostringstream os;
  os << "## Ablation on " << report.scenario << "\n\n";
  os << "Seeds ";
  if (report.seeds.empty()) {
    os << "none";
  } else {
    os << report.seeds.front() << ".." << report.seeds.back();
  }
  os << " (" << report.seeds.size() << " per method), " << report.steps
     << " steps"
     << (report.stop_on_collision ? ", runs end at a collision" : "");
  os << DescribeMethodSettings(report.method_settings);
  os << ". Mean ± std over runs; a total cost of \"inf (k/N collided)\" "
     << "means k of N runs collided."
     << (timing ? "" : " Timing fields omitted (written as 0).") << "\n\n";

  auto total_cost = [](const MethodSummary& s, double scale, int precision) {
    if (s.runs == 0) return std::string("-");
    if (s.collisions > 0) {
      return "inf (" + std::to_string(s.collisions) + "/" +
             std::to_string(s.runs) + " collided)";
    }
    SampleStats scaled = s.total_cost;
    scaled.mean *= scale;
    scaled.std *= scale;
    return MeanStd(scaled, precision);
  };

  // The paper's Table I: total cost in thousands, each run's mean time per
  // stage in seconds, maximum safety loss.
  os << "### Table I\n\n";
  os << "| Method | Total cost (x10^3) | Comp. time per stage [s] "
     << "| Safety loss [m^2] |\n";
  os << "|---|---:|---:|---:|\n";
  for (const MethodSummary& s : report.results) {
    SampleStats seconds = s.run_stage_time_ms;
    seconds.mean = timing ? seconds.mean / 1000.0 : 0.0;
    seconds.std = timing ? seconds.std / 1000.0 : 0.0;
    os << "| " << s.method << " | " << total_cost(s, 1e-3, 3) << " | "
       << MeanStd(seconds, 3) << " | " << MeanStd(s.max_safety_loss, 3)
       << " |\n";
  }

  os << "\n### All statistics\n\n";
  os << "Cost w/o collision averages the runs without collision; stage times "
     << "are over every stage of every run.\n\n";
  os << "| Method | Propagation | Risk | Solver | Runs | Collisions "
     << "| Total cost | Cost w/o collision | Max safety loss [m^2] "
     << "| Min distance [m] | Stage time [ms] | Median [ms] | p95 [ms] "
     << "| Max [ms] | Fallback stages | Infeasible stages | Max violation |\n";
  os << "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:"
     << "|---:|---:|---:|\n";
  for (const MethodSummary& s : report.results) {
    const SampleStats& t = s.stage_time_ms;
    const bool have_t = t.count > 0;
    auto ms = [&](double v) {
      return have_t ? Fixed(timing ? v : 0.0, 3) : std::string("-");
    };
    const std::string time_cell =
        have_t ? ms(t.mean) + " ± " + ms(t.std) : std::string("-");
    std::string runs = std::to_string(s.runs);
    if (s.failed_runs > 0) {
      runs += " (+" + std::to_string(s.failed_runs) + " failed)";
    }
    os << "| " << s.method << " | " << Dash(s.propagation) << " | "
       << Dash(s.risk) << " | " << Dash(s.solver) << " | " << runs << " | "
       << s.collisions << " | " << total_cost(s, 1.0, 1) << " | "
       << MeanStd(s.total_cost_no_collision, 1) << " | "
       << MeanStd(s.max_safety_loss, 3) << " | " << MeanStd(s.min_distance, 2)
       << " | " << time_cell << " | " << ms(t.median) << " | " << ms(t.p95)
       << " | " << ms(t.max) << " | " << s.fallback_stages << " | "
       << s.infeasible_stages << " | " << Sci(s.max_violation) << " |\n";
  }
  bool any_error = false;
  for (const MethodSummary& s : report.results) {
    for (const std::string& e : s.errors) {
      if (!any_error) os << "\nFailed runs:\n\n";
      any_error = true;
      os << "- " << s.method << ", " << e << "\n";
    }
  }
  return os.str();
}

std::string ReportToCsv(const AblationReport& report, bool timing) {
  std::ostringstream os;
  os << "scenario,method,propagation,risk,solver,runs,failed_runs,collisions,"
        "total_cost_mean,total_cost_std,total_cost_no_collision_mean,"
        "total_cost_no_collision_std,stage_time_ms_mean,stage_time_ms_std,"
        "stage_time_ms_median,stage_time_ms_p95,stage_time_ms_max,"
        "max_safety_loss_mean,max_safety_loss_std,min_distance_mean,"
        "min_distance_std,fallback_stages,infeasible_stages,"
        "lane_violation_steps,max_violation,run_mean_stage_time_ms_mean,"
        "run_mean_stage_time_ms_std\n";
  for (const MethodSummary& s : report.results) {
    auto stat = [](const SampleStats& st, double v) {
      return CsvNumber(v, st.count > 0);
    };
    auto time = [&](double v) {
      return CsvNumber(timing ? v : 0.0, s.stage_time_ms.count > 0);
    };
    const SampleStats& t = s.stage_time_ms;
    os << CsvField(report.scenario) << "," << CsvField(s.method) << ","
       << CsvField(s.propagation) << "," << CsvField(s.risk) << ","
       << CsvField(s.solver) << "," << s.runs << "," << s.failed_runs << ","
       << s.collisions << "," << stat(s.total_cost, s.total_cost.mean) << ","
       << stat(s.total_cost, s.total_cost.std) << ","
       << stat(s.total_cost_no_collision, s.total_cost_no_collision.mean) << ","
       << stat(s.total_cost_no_collision, s.total_cost_no_collision.std) << ","
       << time(t.mean) << "," << time(t.std) << "," << time(t.median) << ","
       << time(t.p95) << "," << time(t.max) << ","
       << stat(s.max_safety_loss, s.max_safety_loss.mean) << ","
       << stat(s.max_safety_loss, s.max_safety_loss.std) << ","
       << stat(s.min_distance, s.min_distance.mean) << ","
       << stat(s.min_distance, s.min_distance.std) << "," << s.fallback_stages
       << "," << s.infeasible_stages << "," << s.lane_violation_steps << ","
       << CsvNumber(s.max_violation) << ","
       << CsvNumber(timing ? s.run_stage_time_ms.mean : 0.0,
                    s.run_stage_time_ms.count > 0)
       << ","
       << CsvNumber(timing ? s.run_stage_time_ms.std : 0.0,
                    s.run_stage_time_ms.count > 0)
       << "\n";
  }
  return os.str();
}

namespace {

Json ConfigJson(const AblationReport& report) {
  Json c = Json::object();
  c["scenario"] = report.scenario;
  // The hash of the scenario's content, not the flag: the same scenario may
  // be named by a path on one machine and by its name on another.
  char hex[32];
  std::snprintf(hex, sizeof(hex), "%016llx",
                static_cast<unsigned long long>(report.scenario_fingerprint));
  c["scenario_fingerprint"] = hex;
  c["methods"] = report.methods;
  c["seeds"] = report.seeds;
  RunSettingsToJson(report, &c);
  return c;
}

}  // namespace

std::string ShardToJson(const AblationReport& report, int shard_index,
                        int shard_count, bool timing) {
  Json j = Json::object();
  j["format"] = kShardFormat;
  j["version"] = kShardVersion;
  j["config"] = ConfigJson(report);
  j["shard"] = {{"index", shard_index}, {"count", shard_count}};
  j["scenario_flag"] = report.scenario_flag;
  j["timing"] = timing;
  Json records = Json::array();
  for (const RunRecord& r : report.records)
    records.push_back(RecordJson(r, timing, true));
  j["records"] = std::move(records);
  return j.dump(1) + "\n";
}

bool MergeShardTexts(const std::vector<std::string>& texts,
                     const std::vector<std::string>& names,
                     AblationReport* report, std::string* error) {
  std::string local_error;
  std::string* err = error ? error : &local_error;
  if (texts.empty()) {
    *err = "--merge: no shard files";
    return false;
  }
  Json config;
  std::string config_from;
  std::map<int, std::pair<RunRecord, std::string>> by_job;
  AblationReport merged;
  for (size_t f = 0; f < texts.size(); ++f) {
    const std::string name =
        f < names.size() ? names[f] : "shard " + std::to_string(f);
    try {
      const Json j = Json::parse(texts[f]);
      if (!j.is_object() || !j.contains("format") ||
          j.at("format") != kShardFormat) {
        *err = name + ": not an ablation shard file (no \"format\": \"" +
               std::string(kShardFormat) + "\")";
        return false;
      }
      if (GetInteger<int>(j, "version") != kShardVersion) {
        *err = name + ": shard version " + j.at("version").dump() +
               ", expected " + std::to_string(kShardVersion);
        return false;
      }
      merged.timing = merged.timing && j.at("timing").get<bool>();
      const Json& c = j.at("config");
      if (f == 0) {
        config = c;
        config_from = name;
        merged.scenario = c.at("scenario").get<std::string>();
        merged.scenario_flag = j.at("scenario_flag").get<std::string>();
        merged.scenario_fingerprint = std::strtoull(
            c.at("scenario_fingerprint").get<std::string>().c_str(), nullptr,
            16);
        merged.methods = c.at("methods").get<std::vector<std::string>>();
        merged.seeds.clear();
        for (const Json& seed : c.at("seeds")) {
          if (!seed.is_number_unsigned()) {
            throw std::runtime_error(
                "key \"seeds\": expected unsigned integers, got " +
                seed.dump());
          }
          merged.seeds.push_back(seed.get<uint64_t>());
        }
        merged.steps = GetInteger<int>(c, "steps");
        merged.stop_on_collision = c.at("stop_on_collision").get<bool>();
        merged.method_settings = MethodSettingsFromJson(c);
      } else if (c != config) {
        for (auto it = config.begin(); it != config.end(); ++it) {
          if (!c.contains(it.key()) || c.at(it.key()) != it.value()) {
            *err = name + ": configuration differs from " + config_from +
                   " in \"" + it.key() + "\" (" +
                   (c.contains(it.key()) ? c.at(it.key()).dump() : "missing") +
                   " vs " + it.value().dump() + ")";
            return false;
          }
        }
        *err = name + ": configuration differs from " + config_from;
        return false;
      }
      for (const Json& rj : j.at("records")) {
        RunRecord r = RecordFromJson(rj);
        auto found = by_job.find(r.job);
        if (found != by_job.end()) {
          *err = name + ": run " + std::to_string(r.job) + " (" + r.method +
                 ", seed " + std::to_string(r.seed) + ") is also in " +
                 found->second.second;
          return false;
        }
        by_job.emplace(r.job, std::make_pair(std::move(r), name));
      }
    } catch (const nlohmann::json::exception& e) {
      *err = name + ": malformed shard file: " + e.what();
      return false;
    } catch (const std::runtime_error& e) {
      *err = name + ": malformed shard file: " + e.what();
      return false;
    }
  }
  const size_t total = merged.methods.size() * merged.seeds.size();
  for (const auto& [job, entry] : by_job) {
    const RunRecord& r = entry.first;
    if (job < 0 || static_cast<size_t>(job) >= total) {
      *err = entry.second + ": run index " + std::to_string(job) +
             " outside 0.." + std::to_string(total - 1);
      return false;
    }
    const size_t m = job / merged.seeds.size();
    const size_t s = job % merged.seeds.size();
    if (r.method != merged.methods[m] || r.seed != merged.seeds[s]) {
      *err = entry.second + ": run " + std::to_string(job) + " is " + r.method +
             " seed " + std::to_string(r.seed) + ", expected " +
             merged.methods[m] + " seed " + std::to_string(merged.seeds[s]);
      return false;
    }
  }
  if (by_job.size() != total) {
    for (size_t job = 0; job < total; ++job) {
      if (!by_job.count(static_cast<int>(job))) {
        *err = "--merge: " + std::to_string(total - by_job.size()) + " of " +
               std::to_string(total) + " runs missing, first: " +
               merged.methods[job / merged.seeds.size()] + " seed " +
               std::to_string(merged.seeds[job % merged.seeds.size()]) +
               " (is a shard file missing?)";
        return false;
      }
    }
  }
  merged.records.reserve(total);
  for (auto& [job, entry] : by_job)
    merged.records.push_back(std::move(entry.first));
  merged.results = Summarize(merged.methods, merged.records);
  *report = std::move(merged);
  return true;
}

bool MergeShardFiles(const std::vector<std::string>& paths,
                     AblationReport* report, std::string* error) {
  std::vector<std::string> texts;
  for (const std::string& p : paths) {
    std::ifstream in(p, std::ios::binary);
    if (!in) {
      if (error) *error = "--merge: cannot read " + Quoted(p);
      return false;
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    texts.push_back(ss.str());
  }
  return MergeShardTexts(texts, paths, report, error);
}

namespace {

std::string Render(const AblationReport& report, const AblationOptions& o) {
  const bool timing = o.timing && report.timing;
  switch (o.format) {
    case AblationFormat::kJson:
      return ReportToJson(report, timing);
    case AblationFormat::kCsv:
      return ReportToCsv(report, timing);
    case AblationFormat::kMarkdown:
      break;
  }
  return ReportToMarkdown(report, timing);
}

int ExitCodeFor(const AblationReport& report) {
  for (const RunRecord& r : report.records) {
    if (!r.ok) return 1;
  }
  return 0;
}

}  // namespace

int AblationMain(const std::vector<std::string>& args, std::ostream& out,
                 std::ostream& err) {
  AblationOptions o;
  std::string error;
  auto usage_error = [&](const std::string& message) {
    err << "ablation: " << message << "\n(run with --help for usage)\n";
    return 2;
  };
  if (!ParseAblationFlags(args, &o, &error)) return usage_error(error);
  if (o.help) {
    out << AblationUsage();
    return 0;
  }
  if (o.list) {
    out << AblationListing();
    return 0;
  }

  AblationReport report;
  if (o.merging()) {
    if (!MergeShardFiles(o.merge_files, &report, &error))
      return usage_error(error);
    if (!WriteText(o.output, Render(report, o), out, &error))
      return usage_error(error);
    return ExitCodeFor(report);
  }

  std::optional<Scenario> scenario = LoadScenario(o.scenario, &error);
  if (!scenario) {
    return usage_error("--scenario=" + o.scenario + ": " + error +
                       "; shipped: " + Join(ShippedScenarioNames()));
  }
  for (const std::string& m : o.methods) {
    MethodSpec spec;
    if (!ParseMethod(m, &spec, &error))
      return usage_error("--methods: " + error);
  }
  if (!o.trajectories.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.trajectories, ec);
    if (ec || !std::filesystem::is_directory(o.trajectories)) {
      return usage_error("--trajectories: cannot create directory " +
                         Quoted(o.trajectories));
    }
  }
  if (!o.output.empty()) {
    // Fail before hours of runs, not after.
    std::ofstream probe(o.output, std::ios::app);
    if (!probe)
      return usage_error("--output: cannot write " + Quoted(o.output));
  }

  report.scenario = scenario->name;
  report.scenario_flag = o.scenario;
  report.scenario_fingerprint = Fingerprint(ScenarioToYaml(*scenario));
  report.methods = o.methods;
  for (int s = 0; s < o.seeds; ++s) report.seeds.push_back(o.first_seed + s);
  report.steps = o.steps > 0 ? o.steps : scenario->steps;
  report.stop_on_collision = o.stop_on_collision;
  report.method_settings = o.method_settings;

  std::vector<AblationJob> jobs = MakeJobs(o);
  if (o.sharded()) jobs = ShardJobs(jobs, o.shard_index, o.shard_count);

  RunSettings settings;
  settings.steps = report.steps;
  settings.stop_on_collision = o.stop_on_collision;
  settings.method_settings = o.method_settings;
  settings.trajectories = o.trajectories;

  const auto start = std::chrono::steady_clock::now();
  size_t done = 0;
  auto progress = [&](const RunRecord& r) {
    ++done;
    if (o.quiet && r.ok) return;  // failures are always reported
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    const double eta = elapsed / static_cast<double>(done) *
                       static_cast<double>(jobs.size() - done);
    char buf[160];
    if (r.ok) {
      std::snprintf(buf, sizeof(buf), "cost %.1f%s, %.3f ms/stage",
                    r.metrics.total_cost,
                    r.metrics.collided ? ", collided" : "",
                    MeanOf(r.metrics.stage_time_ms));
    } else {
      std::snprintf(buf, sizeof(buf), "FAILED");
    }
    err << "[" << done << "/" << jobs.size() << "] " << r.method << " seed "
        << r.seed << ": " << buf << (r.ok ? "" : ": " + r.error)
        << " | elapsed " << FormatDuration(elapsed) << ", ETA "
        << FormatDuration(eta) << "\n";
    err.flush();
  };
  report.records = RunJobs(*scenario, jobs, settings, o.jobs, progress);

  if (o.sharded()) {
    const std::string text =
        ShardToJson(report, o.shard_index, o.shard_count, o.timing);
    if (!WriteText(o.output, text, out, &error)) return usage_error(error);
    return ExitCodeFor(report);
  }
  report.results = Summarize(report.methods, report.records);
  if (!WriteText(o.output, Render(report, o), out, &error))
    return usage_error(error);
  return ExitCodeFor(report);
}

}  // namespace riskmpc
