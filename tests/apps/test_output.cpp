// Progress as a terminal and a log file each want it (apps/output.h progress_text).
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "apps/output.h"

namespace stalklab::app {
namespace {

int count(const std::string& s, char c) { return static_cast<int>(std::count(s.begin(), s.end(), c)); }

TEST(Progress, ALogGetsOnePlainLineEachTenthAndNoCarriageReturn) {
  int tenths = -1;
  std::string log;
  for (int k = 0; k <= 1000; ++k)  // 1001 updates, as a run's step loop sends them
    log += progress_text({k / 1000.0, 5.0, "F 1.0 N"}, false, tenths);
  EXPECT_EQ(count(log, '\r'), 0);
  EXPECT_EQ(count(log, '\n'), 11) << log;  // 0 %, 10 %, ..., 100 %
  EXPECT_NE(log.find("   0%  F 1.0 N  5 s left\n"), std::string::npos) << log;
  EXPECT_NE(log.find("  50%  F 1.0 N"), std::string::npos) << log;
  EXPECT_NE(log.find(" 100%  F 1.0 N\n"), std::string::npos) << log;  // done: no time left to state
}

TEST(Progress, ATerminalGetsTheBarRewrittenInPlaceAndANewlineWhenDone) {
  int tenths = -1;
  const std::string mid = progress_text({0.5, 61.0, "F 2 N"}, true, tenths);
  EXPECT_EQ(mid.front(), '\r');
  EXPECT_EQ(count(mid, '\n'), 0);
  EXPECT_NE(mid.find("[###############               ]  50%  F 2 N  1m01s left"), std::string::npos) << mid;
  const std::string done = progress_text({1.0, 0.0, "F 2 N"}, true, tenths);
  EXPECT_EQ(done.back(), '\n');
}

TEST(Progress, ASecondRunInTheSameProcessStartsItsTenthsAgain) {
  int tenths = -1;
  for (double f : {0.0, 0.5, 1.0}) (void)progress_text({f, 1.0, "a"}, false, tenths);
  EXPECT_EQ(tenths, 10);
  EXPECT_FALSE(progress_text({0.0, 1.0, "b"}, false, tenths).empty());  // the rerun's 0 % is printed
  EXPECT_TRUE(progress_text({0.05, 1.0, "b"}, false, tenths).empty());
}

TEST(RunStatus, AnUnstableRunIsRefusedWithItsMessageAndAValidOneIsRead) {
  EXPECT_NO_THROW(refuse_invalid_run(nlohmann::json{{"status", "ok"}, {"F_max_N", 1.0}}));
  EXPECT_NO_THROW(refuse_invalid_run(nlohmann::json{{"F_max_N", 1.0}}));  // written before the status existed
  try {
    refuse_invalid_run(nlohmann::json{{"status", "unstable"}, {"message", "particle 3 left the domain"}});
    ADD_FAILURE() << "an unstable run was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("unstable"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("particle 3 left the domain"), std::string::npos) << e.what();
  }
}

TEST(RunStatus, ANonQuasiStaticRunIsRefusedWithItsRatioUnlessAccepted) {
  const nlohmann::json dynamic{{"status", "ok"},
                               {"F_max_N", 1.0},
                               {"quasi_static", false},
                               {"kinetic_to_work_to_peak_max", 0.0812},
                               {"kinetic_to_work_bound", 0.05}};
  try {
    refuse_invalid_run(dynamic);
    ADD_FAILURE() << "a run above the quasi-static bound was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("not quasi-static"), std::string::npos) << what;
    EXPECT_NE(what.find("0.0812"), std::string::npos) << what;
    EXPECT_NE(what.find("0.05"), std::string::npos) << what;
    EXPECT_NE(what.find("--accept-non-quasi-static"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(refuse_invalid_run(dynamic, RunAcceptance{true}));
  nlohmann::json quasi = dynamic;
  quasi["quasi_static"] = true;
  EXPECT_NO_THROW(refuse_invalid_run(quasi));
  // Accepting inertia never accepts an unstable run.
  EXPECT_THROW(refuse_invalid_run(nlohmann::json{{"status", "unstable"}, {"quasi_static", false}}, RunAcceptance{true}),
               std::runtime_error);
}

}  // namespace
}  // namespace stalklab::app
