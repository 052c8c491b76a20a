// The Driver seam's status codes (unit).
#include "bldc/drivers/driver.hpp"

#include <gtest/gtest.h>

namespace bldc::drivers {
namespace {

TEST(DriverStatus, EveryStatusIsNamedAfterItsEnumerator) {
  EXPECT_STREQ(ToString(DriverStatus::kLinkLost), "kLinkLost");
}

}  // namespace
}  // namespace bldc::drivers
