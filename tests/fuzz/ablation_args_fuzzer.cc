// libFuzzer target for the ablation runner's inputs: the command-line flags
// (ParseAblationFlags, AblationOptions::IsValid, MakeJobs, ShardJobs) and the
// shard files read by --merge (MergeShardTexts and the writers). The first
// byte picks the parser; for flags the rest is split at newlines into
// arguments. Nothing may crash, and every rejection carries a message.
//
//   scripts/fuzz.sh --seconds 60
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "ablation_runner.h"

namespace {

void Require(bool condition, const char* what) {
  if (condition) return;
  std::fprintf(stderr, "ablation_args_fuzzer: %s\n", what);
  std::abort();
}

std::vector<std::string> Split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

void FuzzFlags(const std::string& text) {
  riskmpc::AblationOptions options;
  std::string error;
  if (!riskmpc::ParseAblationFlags(Split(text, '\n'), &options, &error)) {
    Require(!error.empty(), "flag rejected without a message");
    return;
  }
  if (!options.IsValid(&error)) {
    Require(!error.empty(), "options rejected without a message");
    return;
  }
  // Job lists are method-major and sharding partitions them; bounded so
  // that a huge --seeds does not turn into an allocation test.
  // --help and --list exit before anything runs, whatever the other flags.
  if (options.help || options.list || options.merging() ||
      static_cast<double>(options.seeds) * options.methods.size() > 1e5) {
    return;
  }
  const std::vector<riskmpc::AblationJob> jobs = riskmpc::MakeJobs(options);
  Require(jobs.size() == options.methods.size() * options.seeds,
          "MakeJobs size is not methods x seeds");
  // A huge valid shard count (--shard=2/90000000) only makes the check
  // below slow, so the partition is checked for small counts.
  if (options.sharded() && options.shard_count <= 64) {
    size_t total = 0;
    for (int i = 0; i < options.shard_count; ++i) {
      total += riskmpc::ShardJobs(jobs, i, options.shard_count).size();
    }
    Require(total == jobs.size(), "shards do not partition the jobs");
  }
}

void FuzzShards(const std::string& text) {
  // Two shard files separated by a NUL byte, or one.
  std::vector<std::string> texts = Split(text, '\0');
  if (texts.empty()) texts.push_back("");
  std::vector<std::string> names;
  for (size_t i = 0; i < texts.size(); ++i)
    names.push_back("s" + std::to_string(i));
  riskmpc::AblationReport report;
  std::string error;
  if (!riskmpc::MergeShardTexts(texts, names, &report, &error)) {
    Require(!error.empty(), "shard rejected without a message");
    return;
  }
  report.results = riskmpc::Summarize(report.methods, report.records);
  riskmpc::ReportToJson(report, true);
  riskmpc::ReportToMarkdown(report, false);
  riskmpc::ReportToCsv(report, true);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] & 1) {
    FuzzShards(text);
  } else {
    FuzzFlags(text);
  }
  return 0;
}
