// libFuzzer target for the scenario loader: any bytes given to ParseScenario
// must give a scenario or an error naming the source, never a crash, a hang
// or an undefined-behaviour report. An accepted scenario must be valid, and
// its YAML form must read back to a scenario with the same YAML form.
//
//   scripts/fuzz.sh --seconds 60
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include "riskmpc/core/scenario.h"

namespace {

void Require(bool condition, const char* what, const std::string& detail) {
  if (condition) return;
  std::fprintf(stderr, "scenario_loader_fuzzer: %s\n%s\n", what,
               detail.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;
  const std::optional<riskmpc::Scenario> s =
      riskmpc::ParseScenario(text, "fuzz.yaml", &error);
  if (!s) {
    Require(error.find("fuzz.yaml") != std::string::npos,
            "error does not name the source", error);
    return 0;
  }
  std::string why;
  Require(s->IsValid(&why), "accepted scenario is invalid", why);
  const std::string yaml = riskmpc::ScenarioToYaml(*s);
  const std::optional<riskmpc::Scenario> again =
      riskmpc::ParseScenario(yaml, "again.yaml", &error);
  Require(again.has_value(), "YAML form does not read back",
          error + "\n" + yaml);
  Require(riskmpc::ScenarioToYaml(*again) == yaml,
          "round trip changed the scenario", yaml);
  return 0;
}
