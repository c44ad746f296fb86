// Runs on every core (kairos/sim/batch.hpp): the results do not depend on how
// many run at once, seeds parse as the --help says, and the Monte Carlo
// percentiles are the textbook ones.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "kairos/scenario.hpp"
#include "kairos/sim/batch.hpp"

namespace kairos::sim {
namespace {

namespace fs = std::filesystem;

TEST(Batch, SeedsParseAsRangesAndListsAndBadOnesAreNamed) {
  EXPECT_EQ(parse_seeds("1-4"), (std::vector<std::uint64_t>{1, 2, 3, 4}));
  EXPECT_EQ(parse_seeds("7,2,5-6"), (std::vector<std::uint64_t>{7, 2, 5, 6}));
  for (const char* bad : {"", "a", "1-", "-3", "5-2", "1,,2", "1.5"}) {
    try {
      parse_seeds(bad);
      ADD_FAILURE() << "'" << bad << "' accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--seeds"), std::string::npos) << e.what();
    }
  }
}

TEST(Batch, PercentilesInterpolateBetweenRanksAndIgnoreNaN) {
  const std::vector<double> v{5, 1, 4, 2, 3, std::nan("")};
  EXPECT_DOUBLE_EQ(percentile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(percentile(v, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(percentile(v, 1.0), 5.0);
  EXPECT_DOUBLE_EQ(percentile(v, 0.05), 1.2);  // rank 0.2 between 1 and 2
  EXPECT_DOUBLE_EQ(percentile(v, 0.95), 4.8);
  EXPECT_TRUE(std::isnan(percentile({}, 0.5)));
}

TEST(Batch, SeedStatisticsCountAndSpreadEveryFigure) {
  std::vector<nlohmann::json> runs;
  for (int i = 1; i <= 4; ++i)
    runs.push_back({{"scale", 1.0}, {"entry_time_s", i == 4 ? nlohmann::json(nullptr) : nlohmann::json(5.0 + i)},
                    {"deadline_met", i != 4}, {"formation_error_final", 0.1 * i}, {"cost", {{"total", 100.0 * i}}},
                    {"messages", {{"rejected", 10 * i}, {"held_steps", i}}}});
  const auto s = seed_statistics(runs);
  EXPECT_EQ(s["runs"], 4);
  EXPECT_EQ(s["deadline_met"], 3);
  EXPECT_DOUBLE_EQ(s["entry_time_s"]["p50"].get<double>(), 7.0);  // of the three that entered
  EXPECT_DOUBLE_EQ(s["entry_time_s"]["max"].get<double>(), 8.0);
  EXPECT_DOUBLE_EQ(s["J"]["p50"].get<double>(), 250.0);
  EXPECT_DOUBLE_EQ(s["refused_samples"]["min"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(s["held_steps"]["max"].get<double>(), 4.0);
  EXPECT_NE(seed_table({s}).find("| 1 | 4 | 3 | J | 100 |"), std::string::npos) << seed_table({s});
}

// The same seeds on one worker and on three give the same runs, and
// different seeds give different fault draws.
TEST(Batch, ResultsDoNotDependOnHowManyRunAtOnce) {
  const Scenario s = load_scenario(KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml",
                                   {parse_override("time.horizon=2"),
                                    parse_override("faults.events=[{kind: drop, topic: status, start: 0.01, duration: 2, probability: 0.3}]")});
  const auto dir = fs::temp_directory_path() / ("kairos-batch-" + std::to_string(getpid()));
  auto jobs_in = [&](const std::string& sub) {
    std::vector<BatchRun> jobs;
    for (std::uint64_t seed : {1, 2, 3, 4, 5, 6}) jobs.push_back({1.0, seed, (dir / sub / std::to_string(seed)).string(), ""});
    return jobs;
  };
  std::vector<std::size_t> finished;
  const auto one = run_batch(s, jobs_in("one"), 1, [&](std::size_t i) { finished.push_back(i); });
  const auto three = run_batch(s, jobs_in("three"), 3);
  EXPECT_EQ(finished, (std::vector<std::size_t>{0, 1, 2, 3, 4, 5}));  // one worker: in order
  ASSERT_EQ(one.size(), three.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    auto a = one[i], b = three[i];
    a.erase("wall_time_s"), b.erase("wall_time_s");
    EXPECT_EQ(a, b) << "seed " << i + 1;
    EXPECT_EQ(a["seed"], i + 1);
    EXPECT_TRUE(fs::exists(fs::path(jobs_in("three")[i].out_dir) / "telemetry.csv"));
  }
  EXPECT_NE(one[0]["messages"], one[1]["messages"]);  // the seed changes the drops
  fs::remove_all(dir);
}

TEST(Batch, AFailingRunIsReportedAfterTheOthersStop) {
  const Scenario s = load_scenario(KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml", {parse_override("time.horizon=0.1")});
  std::vector<BatchRun> jobs{{1.0, 1, "/proc/kairos-cannot-write-here/a", ""}, {1.0, 2, "/proc/kairos-cannot-write-here/b", ""}};
  EXPECT_THROW(run_batch(s, jobs, 2), std::exception);
}

}  // namespace
}  // namespace kairos::sim
