// What a client may load as a gearbox (io/gearbox_choices.hpp): shipped
// names, and .toml files of the configured directory by file name only;
// special files are refused before they are opened, symlinks only inside the
// directory, and a refusal never tells anything about paths outside it.
#include "gearshift/io/gearbox_choices.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/io/embedded_presets.hpp"

namespace gearshift::io {
namespace {

namespace fs = std::filesystem;

std::string shipped_text(std::string_view name) {
  for (const EmbeddedPreset& preset : embedded_gearboxes()) {
    if (preset.name == name) {
      return std::string(preset.toml);
    }
  }
  return {};
}

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

// A directory for the session (choices/) beside files outside it (outside/).
class GearboxChoicesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("gearshift-choices-" + std::to_string(::getpid()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(dir());
    fs::create_directories(outside());
    write_file(dir() / "mine.toml", shipped_text("c514"));
    write_file(outside() / "secret.toml", shipped_text("c510"));
  }
  void TearDown() override { fs::remove_all(root_); }

  fs::path dir() const { return root_ / "choices"; }
  fs::path outside() const { return root_ / "outside"; }

  // The refusal's message for `name`, with `name` itself taken out: what
  // is left says nothing about the machine beyond the directory.
  std::string refusal(const GearboxChoices& choices, const std::string& name) const {
    try {
      (void)choices.load(name);
    } catch (const InputError& e) {
      std::string message = e.what();
      EXPECT_EQ(e.where(), "gearbox");
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
      for (std::size_t at = name.empty() ? std::string::npos : message.find(name);
           at != std::string::npos; at = message.find(name)) {
        message.erase(at, name.size());
      }
      EXPECT_EQ(message.find(root_.string()), std::string::npos)
          << "names no path of the machine: " << message;
      EXPECT_EQ(message.find("secret"), std::string::npos) << message;
      EXPECT_EQ(message.find("nonesuch"), std::string::npos) << message;
      return message;
    }
    ADD_FAILURE() << "'" << name << "' was loaded";
    return {};
  }

  fs::path root_;
};

TEST_F(GearboxChoicesTest, ShippedNamesAndFilesOfTheDirectoryLoad) {
  const GearboxChoices choices(dir().string());
  EXPECT_EQ(choices.load("c635").name, GearboxChoices().load("c635").name);
  const gearbox::GearboxProfile mine = choices.load("mine.toml");
  EXPECT_EQ(mine.name, GearboxChoices().load("c514").name);
  EXPECT_EQ(mine.origin, "mine.toml") << "messages about the file name it as the client did";
  EXPECT_EQ(choices.file_names(), std::vector<std::string>{"mine.toml"});
}

TEST_F(GearboxChoicesTest, WithoutADirectoryOnlyShippedNamesLoad) {
  const GearboxChoices shipped_only;
  EXPECT_EQ(shipped_only.load("c514").name, GearboxChoices().load("c514").name);
  const std::string message = refusal(shipped_only, "mine.toml");
  EXPECT_NE(message.find("c635"), std::string::npos) << "lists the choices: " << message;
  EXPECT_NE(message.find("--gearbox-dir"), std::string::npos) << message;
}

TEST_F(GearboxChoicesTest, PathsAndNamesThatClimbOutAreRefusedAsNames) {
  const GearboxChoices choices(dir().string());
  const std::string absolute = (outside() / "secret.toml").string();
  for (const std::string& name :
       {absolute, std::string("../outside/secret.toml"), std::string("sub/mine.toml"),
        std::string("..\\outside\\secret.toml"), std::string(".."), std::string("."),
        std::string("..toml"), std::string("mine.toml\n"), std::string("")}) {
    const std::string message = refusal(choices, name);
    EXPECT_NE(message.find("without a directory"), std::string::npos) << name << ": " << message;
  }
}

TEST_F(GearboxChoicesTest, SymlinksOutOfTheDirectoryAreRefusedAlikeWhetherTheTargetExistsOrNot) {
  fs::create_symlink(outside() / "secret.toml", dir() / "leads-out.toml");
  fs::create_symlink(outside() / "nonesuch.toml", dir() / "leads-nowhere.toml");
  fs::create_symlink("/dev/zero", dir() / "zero.toml");
  fs::create_symlink("mine.toml", dir() / "alias.toml");  // inside: fine
  const GearboxChoices choices(dir().string());
  const std::string out = refusal(choices, "leads-out.toml");
  EXPECT_EQ(out, refusal(choices, "leads-nowhere.toml"));
  EXPECT_EQ(out, refusal(choices, "zero.toml"));
  EXPECT_NE(out.find("not a regular file"), std::string::npos) << out;
  EXPECT_EQ(choices.load("alias.toml").name, GearboxChoices().load("c514").name);
}

TEST_F(GearboxChoicesTest, FifoAndDirectoryAreRefusedWithoutBlocking) {
  ASSERT_EQ(::mkfifo((dir() / "pipe.toml").c_str(), 0600), 0);
  fs::create_directories(dir() / "folder.toml");
  const GearboxChoices choices(dir().string());
  // On a thread: opening a FIFO for reading would block until a writer came.
  auto refused = std::async(std::launch::async, [&] {
    return std::make_pair(refusal(choices, "pipe.toml"), refusal(choices, "folder.toml"));
  });
  ASSERT_EQ(refused.wait_for(std::chrono::seconds(5)), std::future_status::ready)
      << "loading a FIFO blocked";
  const auto [pipe, folder] = refused.get();
  EXPECT_NE(pipe.find("not a regular file"), std::string::npos) << pipe;
  EXPECT_EQ(pipe, folder);
}

TEST_F(GearboxChoicesTest, AMissingFileAndAnUnknownNameAreRefusedListingTheChoices) {
  const GearboxChoices choices(dir().string());
  const std::string missing = refusal(choices, "nonesuch.toml");
  EXPECT_NE(missing.find("no file"), std::string::npos) << missing;
  EXPECT_NE(missing.find("mine.toml"), std::string::npos) << "lists the directory: " << missing;
  EXPECT_NE(missing.find("c635"), std::string::npos) << missing;
  const std::string unknown = refusal(choices, "c999");
  EXPECT_NE(unknown.find("unknown"), std::string::npos) << unknown;
}

TEST_F(GearboxChoicesTest, AFileLargerThanOneMebibyteIsRefused) {
  write_file(dir() / "huge.toml", std::string((std::size_t{1} << 20) + 1, '#'));
  const std::string message = refusal(GearboxChoices(dir().string()), "huge.toml");
  EXPECT_NE(message.find("larger than"), std::string::npos) << message;
}

TEST_F(GearboxChoicesTest, ADirectoryThatIsNoneIsAnInputErrorOfItsOption) {
  for (const fs::path& bad : {root_ / "nonesuch", dir() / "mine.toml"}) {
    try {
      const GearboxChoices choices(bad.string());
      ADD_FAILURE() << bad << " was taken as a directory";
    } catch (const InputError& e) {
      EXPECT_EQ(e.where(), "--gearbox-dir");
    }
  }
}

}  // namespace
}  // namespace gearshift::io
