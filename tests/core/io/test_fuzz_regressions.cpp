// Replays every input the fuzzers ever crashed on (tests/data/fuzz_regressions/<target>/<file>) through
// the same function the fuzz target calls, with floating-point traps on. One test per file, registered
// at start-up. A file named "open-*" is a crash not yet fixed in the core: it is registered as
// DISABLED_ (listed, not run; run it with --gtest_also_run_disabled_tests) and documented in
// docs/limits.md; renaming it drops the prefix once the fix lands.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "../fuzz/fuzz_targets.h"

namespace {

namespace fs = std::filesystem;
using Target = int (*)(const std::uint8_t*, std::size_t);

const std::map<std::string, Target>& targets() {
  static const std::map<std::string, Target> t = {
      {"tetgen", cleave::fuzz::tetgenOne}, {"gmsh", cleave::fuzz::gmshOne}, {"medit", cleave::fuzz::meditOne},
      {"vtu", cleave::fuzz::vtuOne},       {"obj", cleave::fuzz::objOne},   {"snapshot", cleave::fuzz::snapshotOne},
  };
  return t;
}

std::vector<std::uint8_t> readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class Replay : public ::testing::Test {
 public:
  Replay(Target target, fs::path file) : target_(target), file_(std::move(file)) {}
  void TestBody() override {
    const std::vector<std::uint8_t> bytes = readBytes(file_);
    EXPECT_EQ(target_(bytes.data(), bytes.size()), 0) << file_;
  }

 private:
  Target target_;
  fs::path file_;
};

// Test names must be C identifiers; fuzzer file names are hashes with dashes.
std::string identifier(std::string s) {
  std::replace_if(s.begin(), s.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
  return s;
}

int registerReplays() {
  const fs::path root = fs::path(CLEAVE_TEST_DATA) / "fuzz_regressions";
  int registered = 0;
  for (const auto& [name, target] : targets()) {
    const fs::path dir = root / name;
    if (!fs::is_directory(dir)) continue;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir))
      if (entry.is_regular_file() && entry.path().filename() != "README.md") files.push_back(entry.path());
    std::sort(files.begin(), files.end());  // deterministic test order
    for (const fs::path& file : files) {
      const std::string base = file.filename().string();
      const bool open = base.rfind("open-", 0) == 0;
      const std::string test = (open ? "DISABLED_" : "") + identifier(base);
      const Target t = target;
      ::testing::RegisterTest(("FuzzRegression_" + name).c_str(), test.c_str(), nullptr, file.string().c_str(),
                              __FILE__, __LINE__, [t, file]() -> ::testing::Test* { return new Replay(t, file); });
      ++registered;
    }
  }
  return registered;
}

const int kRegistered = registerReplays();

// The replay is only as good as its file list: an empty or missing directory would pass silently.
// docs/limits.md promises the two snapshot crashes ever found (F1, F2) are replayed.
TEST(FuzzRegressions, CorpusIsPresent) {
  const fs::path root = fs::path(CLEAVE_TEST_DATA) / "fuzz_regressions";
  ASSERT_TRUE(fs::is_directory(root));
  EXPECT_GT(kRegistered, 0);
  EXPECT_GE(kRegistered, 2);
  for (const char* f : {"snapshot/memcpy-null-empty-array.bin", "snapshot/piece-with-repeated-node.bin"})
    EXPECT_TRUE(fs::is_regular_file(root / f)) << f << " (docs/limits.md F1, F2)";
}

// The snapshot seeds must restore: otherwise the snapshot fuzzer would only ever test the rejection path.
TEST(FuzzRegressions, SnapshotSeedsRestore) {
  const auto seeds = cleave::fuzz::snapshotSeeds();
  ASSERT_GE(seeds.size(), 2u);
  for (const auto& seed : seeds) {
    cleave::Body body = cleave::Body::create(cleave::fuzz::snapshotAsset(), cleave::fuzz::snapshotSettings()).value();
    EXPECT_TRUE(body.restoreState(seed).ok());
    EXPECT_EQ(cleave::fuzz::snapshotOne(seed.data(), seed.size()), 0);
  }
}

}  // namespace
