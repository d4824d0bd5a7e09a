#include "client/cpp/progress_bar.h"

#include <gtest/gtest.h>

namespace grasp::client {
namespace {

TEST(ProgressBar, EtaIsTheElapsedTimePerChunkTimesTheChunksLeft) {
  EXPECT_DOUBLE_EQ(EtaSeconds(4.0, 2, 10), 16.0);  // 2 s a chunk, 8 left
  EXPECT_DOUBLE_EQ(EtaSeconds(3.0, 3, 4), 1.0);
}

TEST(ProgressBar, EtaIsUnknownBeforeTheFirstChunkAndZeroAtTheEnd) {
  EXPECT_LT(EtaSeconds(1.0, 0, 10), 0.0);
  EXPECT_DOUBLE_EQ(EtaSeconds(7.0, 10, 10), 0.0);
}

TEST(ProgressBar, LineShowsTheCellsTheCountAndTheEtaInWholeSecondsRoundedUp) {
  EXPECT_EQ(ProgressLine(1, 3, 5.5), "[##########                    ] 1/3 chunks  ETA 11 s");
  EXPECT_EQ(ProgressLine(2, 10, 4.1), "[######                        ] 2/10 chunks  ETA 17 s");
  EXPECT_EQ(ProgressLine(3, 3, 9.0), "[##############################] 3/3 chunks");
}

}  // namespace
}  // namespace grasp::client
