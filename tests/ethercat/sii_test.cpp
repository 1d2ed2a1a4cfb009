#include "gearshift/ethercat/sii.hpp"

#include <array>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat::sii_test {

SiiInfo simulated_slave_info() {
  SiiInfo info;
  info.station_alias = 0x0007;
  info.vendor_id = 0xE0000001;
  info.product_code = 0x00000001;
  info.revision = 1;
  info.serial = 1001;
  info.rx_mailbox = {0x1000, 128};
  info.tx_mailbox = {0x1080, 128};
  info.mailbox_protocols = mailbox_protocol::kCoe;
  info.name = "gearshift simulated slave";
  info.sync_managers = {{0x1000, 128, 0x26, 1, 1},
                        {0x1080, 128, 0x22, 1, 2},
                        {0x1100, 6, 0x64, 1, 3},
                        {0x1180, 10, 0x20, 1, 4}};
  info.distributed_clocks = true;
  return info;
}

TEST(SiiChecksum, IsCrc8WithPolynomial07AndInitialValueFF) {
  // Worked by hand from the definition: 0xFF ^ 0xFF leaves 0, which eight
  // shifts keep at 0; 0xFF ^ 0xFE leaves 0x01, shifted up to 0x80 in seven
  // steps, and the eighth shifts the top bit out and XORs 0x07.
  EXPECT_EQ(sii_checksum(std::array<std::uint8_t, 1>{0xFF}), 0x00);
  EXPECT_EQ(sii_checksum(std::array<std::uint8_t, 1>{0xFE}), 0x07);
  // The published check value of this CRC-8 (polynomial 0x07, init 0xFF,
  // unreflected, no final XOR) over the ASCII bytes "123456789".
  const std::string check = "123456789";
  EXPECT_EQ(
      sii_checksum(std::span(reinterpret_cast<const std::uint8_t*>(check.data()), check.size())),
      0xFB);
  // An SII header's words 0-6 (PDI control 0x0C80, PDI configuration
  // 0xE088, the rest 0): 0x36 by the same definition (computed with an
  // independent bitwise implementation).
  const std::array<std::uint8_t, 14> header{0x80, 0x0C, 0x88, 0xE0};
  EXPECT_EQ(sii_checksum(header), 0x36);
}

TEST(SiiImage, BuildThenParseRoundTripsEveryField) {
  const SiiInfo info = simulated_slave_info();
  const std::vector<std::uint8_t> image = build_sii_image(info);
  ASSERT_GE(image.size(), 128U);
  EXPECT_EQ(image.size() % 2, 0U);
  EXPECT_EQ(image[14], sii_checksum(std::span(image).first(14)));
  EXPECT_EQ(load_le32(image.data() + 2 * sii_word::kVendorId), 0xE0000001U);
  EXPECT_EQ(load_le16(image.data() + 2 * sii_word::kStandardRxMailboxOffset), 0x1000);
  EXPECT_EQ(load_le16(image.data() + 2 * sii_word::kMailboxProtocols), mailbox_protocol::kCoe);
  EXPECT_EQ(load_le16(image.data() + 2 * sii_word::kFirstCategory),
            static_cast<std::uint16_t>(SiiCategory::strings));
  EXPECT_EQ(load_le16(image.data() + image.size() - 4), 0xFFFF) << "ends with the end category";

  const SiiInfo back = parse_sii_image(image);
  EXPECT_EQ(back.station_alias, info.station_alias);
  EXPECT_EQ(back.vendor_id, info.vendor_id);
  EXPECT_EQ(back.product_code, info.product_code);
  EXPECT_EQ(back.revision, info.revision);
  EXPECT_EQ(back.serial, info.serial);
  EXPECT_EQ(back.rx_mailbox.offset, 0x1000);
  EXPECT_EQ(back.rx_mailbox.size, 128);
  EXPECT_EQ(back.tx_mailbox.offset, 0x1080);
  EXPECT_EQ(back.tx_mailbox.size, 128);
  EXPECT_EQ(back.mailbox_protocols, mailbox_protocol::kCoe);
  EXPECT_EQ(back.name, "gearshift simulated slave");
  ASSERT_EQ(back.sync_managers.size(), 4U);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(back.sync_managers[i].start, info.sync_managers[i].start) << i;
    EXPECT_EQ(back.sync_managers[i].length, info.sync_managers[i].length) << i;
    EXPECT_EQ(back.sync_managers[i].control, info.sync_managers[i].control) << i;
    EXPECT_EQ(back.sync_managers[i].enable, info.sync_managers[i].enable) << i;
    EXPECT_EQ(back.sync_managers[i].type, info.sync_managers[i].type) << i;
  }
  EXPECT_TRUE(back.distributed_clocks);
}

TEST(SiiImage, WithoutNameOrDcParsesToAnEmptyNameAndNoDc) {
  SiiInfo info = simulated_slave_info();
  info.name.clear();
  info.distributed_clocks = false;
  info.sync_managers.clear();
  const SiiInfo back = parse_sii_image(build_sii_image(info));
  EXPECT_EQ(back.name, "");
  EXPECT_FALSE(back.distributed_clocks);
  EXPECT_TRUE(back.sync_managers.empty());
  EXPECT_EQ(back.vendor_id, info.vendor_id);
}

TEST(SiiImage, AFlippedHeaderByteNamesWordSevenAndBothChecksums) {
  std::vector<std::uint8_t> image = build_sii_image(simulated_slave_info());
  const std::uint8_t stored = image[14];
  image[2] ^= 0x01;  // a bit of word 1
  const std::uint8_t computed = sii_checksum(std::span(image).first(14));
  ASSERT_NE(stored, computed);
  char expected[96];
  std::snprintf(expected, sizeof expected,
                "SII checksum 0x%02X at word 0x0007 does not match the computed 0x%02X", stored,
                computed);
  try {
    parse_sii_image(image);
    FAIL() << "no SiiError";
  } catch (const SiiError& error) {
    EXPECT_STREQ(error.what(), expected);
  }
}

TEST(SiiImage, ACategoryRunningPastTheImageIsAnError) {
  std::vector<std::uint8_t> image = build_sii_image(simulated_slave_info());
  // The first category (strings, at word 0x0040) claims 1000 words.
  store_le16(image.data() + 2 * sii_word::kFirstCategory + 2, 1000);
  try {
    parse_sii_image(image);
    FAIL() << "no SiiError";
  } catch (const SiiError& error) {
    const std::string text = error.what();
    EXPECT_NE(text.find("category 10 at word 0x0040"), std::string::npos) << text;
    EXPECT_NE(text.find("runs past the end"), std::string::npos) << text;
  }
}

TEST(SiiImage, AStringRunningPastItsCategoryIsAnError) {
  std::vector<std::uint8_t> image = build_sii_image(simulated_slave_info());
  image[2 * sii_word::kFirstCategory + 5] = 200;  // the name's length byte
  EXPECT_THROW(parse_sii_image(image), SiiError);
}

TEST(SiiImage, AnImageShorterThanItsHeaderIsAnError) {
  const std::vector<std::uint8_t> image(100, 0);
  EXPECT_THROW(parse_sii_image(image), SiiError);
}

TEST(SiiImage, AnImageEndingAtACategoryBoundaryWithoutTheEndMarkerParses) {
  std::vector<std::uint8_t> image = build_sii_image(simulated_slave_info());
  image.resize(image.size() - 4);  // drop the end category
  EXPECT_EQ(parse_sii_image(image).name, "gearshift simulated slave");
}

}  // namespace gearshift::ethercat::sii_test
