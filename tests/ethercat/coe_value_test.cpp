#include "gearshift/ethercat/coe_value.hpp"

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"

namespace gearshift::ethercat::coe_value_test {

using Bytes = std::vector<std::uint8_t>;

TEST(SdoAddress, ParsesHexadecimalIndexAndSubindexWithOrWithoutPrefix) {
  EXPECT_EQ(parse_sdo_address("0x1018:01", "ADDRESS"), (SdoAddress{0x1018, 0x01}));
  EXPECT_EQ(parse_sdo_address("6060:0", "ADDRESS"), (SdoAddress{0x6060, 0x00}));
  EXPECT_EQ(parse_sdo_address("1a00:0x10", "ADDRESS"), (SdoAddress{0x1A00, 0x10}));
  EXPECT_EQ(format_sdo_address({0x1A00, 0x10}), "0x1A00:10");
}

TEST(SdoAddress, RefusesMalformedTextNamingTheArgumentAndTheExpectedForm) {
  for (const char* bad : {"1018", "1018:", ":1", "0x10000:0", "1018:100", "10g8:1", "-1:0", ""}) {
    try {
      parse_sdo_address(bad, "INDEX:SUBINDEX");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.where(), "INDEX:SUBINDEX");
      EXPECT_NE(std::string(e.what()).find("expected INDEX:SUBINDEX in hexadecimal"),
                std::string::npos);
    }
  }
}

TEST(CoeValue, EncodesIntegersLittleEndianWithinTheirRange) {
  EXPECT_EQ(encode_coe_value(CoeType::u8, "255", "VALUE"), (Bytes{0xFF}));
  EXPECT_EQ(encode_coe_value(CoeType::u16, "0x1A00", "VALUE"), (Bytes{0x00, 0x1A}));
  EXPECT_EQ(encode_coe_value(CoeType::i8, "-128", "VALUE"), (Bytes{0x80}));
  EXPECT_EQ(encode_coe_value(CoeType::i16, "-2", "VALUE"), (Bytes{0xFE, 0xFF}));
  EXPECT_EQ(encode_coe_value(CoeType::u32, "0x60400010", "VALUE"), (Bytes{0x10, 0x00, 0x40, 0x60}));
  EXPECT_EQ(encode_coe_value(CoeType::i64, "-1", "VALUE"), Bytes(8, 0xFF));
  EXPECT_THROW(encode_coe_value(CoeType::u8, "256", "VALUE"), InputError);
  EXPECT_THROW(encode_coe_value(CoeType::u8, "-1", "VALUE"), InputError);
  EXPECT_THROW(encode_coe_value(CoeType::i8, "128", "VALUE"), InputError);
  EXPECT_THROW(encode_coe_value(CoeType::u16, "12abc", "VALUE"), InputError);
  EXPECT_THROW(encode_coe_value(CoeType::u16, "", "VALUE"), InputError);
}

TEST(CoeValue, OutOfRangeMessageNamesTheTypeAndItsRange) {
  try {
    encode_coe_value(CoeType::u8, "300", "VALUE");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "VALUE: expected an integer in [0, 255] for type u8, got '300'");
  }
}

TEST(CoeValue, EncodesRealsStringsAndOctets) {
  EXPECT_EQ(encode_coe_value(CoeType::f32, "1", "VALUE"), (Bytes{0x00, 0x00, 0x80, 0x3F}));
  EXPECT_THROW(encode_coe_value(CoeType::f32, "1e39", "VALUE"), InputError);
  EXPECT_THROW(encode_coe_value(CoeType::f64, "nan", "VALUE"), InputError);
  EXPECT_EQ(encode_coe_value(CoeType::string, "AKD", "VALUE"), (Bytes{'A', 'K', 'D'}));
  EXPECT_EQ(encode_coe_value(CoeType::octets, "0a 1B2c", "VALUE"), (Bytes{0x0A, 0x1B, 0x2C}));
  EXPECT_THROW(encode_coe_value(CoeType::octets, "0a1", "VALUE"), InputError);
  EXPECT_THROW(encode_coe_value(CoeType::octets, "zz", "VALUE"), InputError);
}

TEST(CoeValue, FormatsWhatItEncodesBack) {
  EXPECT_EQ(format_coe_value(CoeType::u16, encode_coe_value(CoeType::u16, "4096", "V")),
            "4096 (0x1000)");
  EXPECT_EQ(format_coe_value(CoeType::i16, encode_coe_value(CoeType::i16, "-300", "V")), "-300");
  EXPECT_EQ(format_coe_value(CoeType::i64, encode_coe_value(CoeType::i64, "-9", "V")), "-9");
  EXPECT_EQ(format_coe_value(CoeType::f64, encode_coe_value(CoeType::f64, "0.25", "V")), "0.25");
  EXPECT_EQ(format_coe_value(CoeType::string, Bytes{'a', 'b', 0, 'c'}), "ab");
  // A size that does not fit the type is shown as bytes, not misread.
  EXPECT_EQ(format_coe_value(CoeType::u32, Bytes{0x01, 0x02}), "01 02");
}

TEST(CoeType, NamesRoundTripAndSizes) {
  for (const char* name :
       {"u8", "u16", "u32", "u64", "i8", "i16", "i32", "i64", "f32", "f64", "string", "octets"}) {
    const auto type = parse_coe_type(name);
    ASSERT_TRUE(type.has_value()) << name;
    EXPECT_EQ(coe_type_name(*type), name);
  }
  EXPECT_FALSE(parse_coe_type("uint8").has_value());
  EXPECT_EQ(coe_type_size(CoeType::i32), 4U);
  EXPECT_EQ(unsigned_type_of_size(2), CoeType::u16);
  EXPECT_FALSE(unsigned_type_of_size(3).has_value());
}

}  // namespace gearshift::ethercat::coe_value_test
