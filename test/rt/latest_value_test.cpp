#include "bldc/rt/latest_value.hpp"

#include <gtest/gtest.h>

namespace bldc::rt {
namespace {

struct Command {
  double omega_ref_rad_s;
  int sequence;
};

TEST(LatestValue, HasNothingToReadBeforeTheFirstWrite) {
  LatestValue<Command> mailbox;
  Command out{-1.0, -1};
  EXPECT_FALSE(mailbox.TryRead(out));
  EXPECT_EQ(out.sequence, -1);
}

TEST(LatestValue, DeliversEachFreshWriteExactlyOnce) {
  LatestValue<Command> mailbox;
  mailbox.Write({100.0, 1});
  Command out{};
  ASSERT_TRUE(mailbox.TryRead(out));
  EXPECT_EQ(out.sequence, 1);
  EXPECT_EQ(out.omega_ref_rad_s, 100.0);
  out = {-1.0, -1};
  EXPECT_FALSE(mailbox.TryRead(out));
  EXPECT_EQ(out.sequence, -1);  // untouched when there is nothing new
  mailbox.Write({200.0, 2});
  ASSERT_TRUE(mailbox.TryRead(out));
  EXPECT_EQ(out.sequence, 2);
  EXPECT_FALSE(mailbox.TryRead(out));
}

TEST(LatestValue, GivesOnlyTheLatestOfSeveralWritesMadeBetweenReads) {
  LatestValue<Command> mailbox;
  for (int i = 1; i <= 10; ++i) mailbox.Write({10.0 * i, i});
  Command out{};
  ASSERT_TRUE(mailbox.TryRead(out));
  EXPECT_EQ(out.sequence, 10);
  EXPECT_EQ(out.omega_ref_rad_s, 100.0);
  EXPECT_FALSE(mailbox.TryRead(out));
  // Many rounds so that every buffer takes every role.
  for (int round = 0; round < 50; ++round) {
    const int writes = 1 + round % 4;
    for (int i = 0; i < writes; ++i) mailbox.Write({0.0, 1000 * round + i});
    ASSERT_TRUE(mailbox.TryRead(out));
    ASSERT_EQ(out.sequence, 1000 * round + writes - 1);
    ASSERT_FALSE(mailbox.TryRead(out));
  }
}

}  // namespace
}  // namespace bldc::rt
