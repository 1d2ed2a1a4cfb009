// Which Host and Origin headers are answered (serve/host_policy.hpp): the
// bound address with its port, localhost on loopback, IP literals on a
// wildcard, the --allow-host names; never another DNS name.
#include "gearshift/serve/host_policy.hpp"

#include <string>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"

namespace gearshift::serve {
namespace {

TEST(HostPolicy, BoundToLoopbackItAcceptsTheAddressAndLocalhostWithThePort) {
  const HostPolicy policy("127.0.0.1", 8765, {});
  for (const std::string host : {"127.0.0.1:8765", "localhost:8765", "LOCALHOST:8765"}) {
    EXPECT_TRUE(policy.accepts_host(host)) << host;
  }
  for (const std::string host :
       {"127.0.0.1", "127.0.0.1:8766", "127.0.0.2:8765", "[::1]:8765", "evil.example:8765",
        "localhost", "", ":8765", "127.0.0.1:8765:1", "127.0.0.1:0", "127.0.0.1:abc", "127.1:8765",
        "localhost.:8765", "127.0.0.1 :8765", "[127.0.0.1]:8765"}) {
    EXPECT_FALSE(policy.accepts_host(host)) << host;
  }
  EXPECT_NE(policy.describe().find("127.0.0.1:8765"), std::string::npos) << policy.describe();
  EXPECT_NE(policy.describe().find("localhost:8765"), std::string::npos) << policy.describe();
}

TEST(HostPolicy, WithoutAPortTheHostMeansPort80) {
  const HostPolicy policy("127.0.0.1", 80, {});
  EXPECT_TRUE(policy.accepts_host("127.0.0.1"));
  EXPECT_TRUE(policy.accepts_host("localhost"));
  EXPECT_FALSE(policy.accepts_host("127.0.0.1:8765"));
}

TEST(HostPolicy, Ipv6AddressesCompareInAnySpelling) {
  const HostPolicy policy("::1", 8765, {});
  EXPECT_TRUE(policy.accepts_host("[::1]:8765"));
  EXPECT_TRUE(policy.accepts_host("[0:0:0:0:0:0:0:1]:8765"));
  EXPECT_TRUE(policy.accepts_host("localhost:8765"));
  EXPECT_FALSE(policy.accepts_host("::1:8765")) << "an IPv6 host needs brackets";
  EXPECT_FALSE(policy.accepts_host("[::2]:8765"));
  EXPECT_FALSE(policy.accepts_host("[::1"));
}

TEST(HostPolicy, BoundToAWildcardItAcceptsIpLiteralsButNoDnsName) {
  for (const std::string wildcard : {"0.0.0.0", "::"}) {
    const HostPolicy policy(wildcard, 8765, {});
    for (const std::string host :
         {"127.0.0.1:8765", "192.168.1.5:8765", "[fe80::1]:8765", "[::1]:8765", "localhost:8765"}) {
      EXPECT_TRUE(policy.accepts_host(host)) << wildcard << " " << host;
    }
    for (const std::string host :
         {"evil.example:8765", "192.168.1.5:8766", "192.168.1.5", "127.1:8765", "gearshift:8765"}) {
      EXPECT_FALSE(policy.accepts_host(host)) << wildcard << " " << host;
    }
  }
}

TEST(HostPolicy, BoundToAnotherAddressLocalhostIsNotAccepted) {
  const HostPolicy policy("192.168.1.5", 8765, {});
  EXPECT_TRUE(policy.accepts_host("192.168.1.5:8765"));
  EXPECT_FALSE(policy.accepts_host("localhost:8765"));
  EXPECT_FALSE(policy.accepts_host("127.0.0.1:8765"));
}

TEST(HostPolicy, BoundToTheNameLocalhostBothLoopbackAddressesAreAccepted) {
  const HostPolicy policy("localhost", 8765, {});
  for (const std::string host : {"localhost:8765", "127.0.0.1:8765", "[::1]:8765"}) {
    EXPECT_TRUE(policy.accepts_host(host)) << host;
  }
  EXPECT_FALSE(policy.accepts_host("127.0.0.2:8765"));
}

TEST(HostPolicy, AllowedHostsAreAcceptedOnTheirOwnPortOrTheBoundOne) {
  const HostPolicy policy("127.0.0.1", 8765, {"Box.Local", "tunnel.example:9000", "10.0.0.7"});
  EXPECT_TRUE(policy.accepts_host("box.local:8765"));
  EXPECT_TRUE(policy.accepts_host("BOX.local:8765"));
  EXPECT_TRUE(policy.accepts_host("tunnel.example:9000"));
  EXPECT_TRUE(policy.accepts_host("10.0.0.7:8765"));
  EXPECT_FALSE(policy.accepts_host("tunnel.example:8765"));
  EXPECT_FALSE(policy.accepts_host("box.local:9000"));
  EXPECT_FALSE(policy.accepts_host("sub.box.local:8765"));
}

TEST(HostPolicy, AnOriginMustBeHttpAndAnAcceptedHost) {
  const HostPolicy policy("127.0.0.1", 8765, {});
  EXPECT_TRUE(policy.accepts_origin("http://127.0.0.1:8765"));
  EXPECT_TRUE(policy.accepts_origin("http://localhost:8765"));
  EXPECT_TRUE(policy.accepts_origin("HTTP://localhost:8765"));
  for (const std::string origin :
       {"null", "", "https://127.0.0.1:8765", "http://127.0.0.1:8765/", "http://evil.example",
        "http://127.0.0.1", "127.0.0.1:8765", "http://", "file://", "http://user@127.0.0.1:8765"}) {
    EXPECT_FALSE(policy.accepts_origin(origin)) << origin;
  }
}

TEST(HostPolicy, AllowedHostNamesAreCheckedAsOptions) {
  for (const std::string good : {"box.local", "box", "10.0.0.7", "[fe80::1]", "box:9000"}) {
    EXPECT_NO_THROW(check_allowed_host(good)) << good;
  }
  for (const std::string bad :
       {"", "two words", "box:0", "box:65536", "http://box", "a/b", "[nonsense]", "-box", "box:"}) {
    try {
      check_allowed_host(bad);
      ADD_FAILURE() << "'" << bad << "' was taken";
    } catch (const InputError& e) {
      EXPECT_EQ(e.where(), "--allow-host") << bad;
    }
  }
}

}  // namespace
}  // namespace gearshift::serve
