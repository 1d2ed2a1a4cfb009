#include "gearshift/core/text.hpp"

#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace gearshift {
namespace {

TEST(Printable, AValueThatRoundsToZeroPrintsWithoutAMinusSign) {
  EXPECT_EQ(fmt::format("{:+.2f}", -0.004), "-0.00");  // what it guards against
  EXPECT_EQ(fmt::format("{:+.2f}", printable(-0.004, 2)), "+0.00");
  EXPECT_EQ(fmt::format("{:.1f}", printable(-0.04, 1)), "0.0");
  EXPECT_EQ(fmt::format("{:+.0f}", printable(-0.4, 0)), "+0");
}

TEST(Printable, AnyOtherValueIsKeptAsItIs) {
  EXPECT_EQ(printable(-0.0051, 2), -0.0051);  // rounds to -0.01
  EXPECT_EQ(fmt::format("{:+.2f}", printable(-0.006, 2)), "-0.01");
  EXPECT_EQ(printable(12.3456, 2), 12.3456);
  EXPECT_EQ(printable(0.004, 2), 0.0);
}

}  // namespace
}  // namespace gearshift
