// Faults in the ablation runner's inputs found by tests/fuzz.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "ablation_runner.h"

namespace riskmpc {
namespace {

// One shard file of a tiny path-follower study.
std::string ShardText() {
  std::ostringstream out, err;
  const int code =
      AblationMain({"--methods=path-follower", "--seeds=2", "--steps=3",
                    "--shard=0/2", "--no_timing", "--quiet", "--format=json"},
                   out, err);
  EXPECT_EQ(code, 0) << err.str();
  return out.str();
}

std::string Replace(std::string text, const std::string& from,
                    const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(MergeShardTexts, ReadsBackAShardFileOfTheRunner) {
  AblationReport report;
  std::string error;
  const std::string text = ShardText();
  // Half of the jobs: the merge reports the missing ones, not a parse error.
  EXPECT_FALSE(MergeShardTexts({text}, {"s0"}, &report, &error));
  EXPECT_EQ(error.find("malformed"), std::string::npos) << error;
}

// Found by ablation_args_fuzzer (tests/fuzz/crashes/ablation_args_fuzzer/
// shard_steps_float_overflow): an integer field holding a floating-point
// value beyond the range of int is converted by a cast, which is undefined
// behaviour (UndefinedBehaviorSanitizer: "3e+48 is outside the range of
// representable values of type 'int'", bench/ablation_runner.cc,
// RecordFromJson, j.at("steps").get<int>()). The shard should be rejected
// as malformed, naming the key. Disabled until RecordFromJson checks
// integer fields.
TEST(MergeShardTexts, RejectsAnIntegerFieldHoldingAHugeFloat) {
  for (const char* key : {"\"steps\": 3,", "\"fallback_stages\": 0,"}) {
    std::string bad = ShardText();
    const std::string k =
        std::string(key).substr(0, std::string(key).find(':'));
    bad = Replace(bad, key, k + ": 3e48,");
    AblationReport report;
    std::string error;
    EXPECT_FALSE(MergeShardTexts({bad}, {"bad.json"}, &report, &error));
    EXPECT_NE(error.find("bad.json"), std::string::npos) << error;
    EXPECT_NE(error.find(k.substr(1, k.size() - 2)), std::string::npos)
        << error;
  }
}

}  // namespace
}  // namespace riskmpc
