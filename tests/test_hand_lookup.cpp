// Tests of hand/hand_lookup.h: a hand by file or by a shipped hand's name, the
// lookup of the CLI's --hand and the Python module's hand=.

#include <graspability/hand/hand_lookup.h>
#include <graspability/hand/hand_model.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using graspability::HandModel;
using graspability::loadHandByNameOrFile;
using graspability::resolveHandFile;
using graspability::shippedHandFolders;

const fs::path kHands = fs::path(GRASPABILITY_SOURCE_DIR) / "hands";

std::string errorOf(const std::string& arg) {
  try {
    resolveHandFile(arg);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// The build tree's library finds the source tree's hands/.
TEST(HandLookup, TheSourceTreesHandsAreShipped) {
  const std::vector<std::string> folders = shippedHandFolders();
  EXPECT_NE(std::find(folders.begin(), folders.end(), kHands.lexically_normal().string()),
            folders.end());
}

// A name, with or without .yaml, is that file of the hands folder.
TEST(HandLookup, ANameIsItsShippedFile) {
  for (const std::string name : {"parallel_wide", "parallel_wide.yaml"}) {
    const fs::path file = resolveHandFile(name);
    EXPECT_TRUE(fs::equivalent(file, kHands / "parallel_wide.yaml")) << file;
    EXPECT_TRUE(loadHandByNameOrFile(name) ==
                HandModel::fromFile((kHands / "parallel_wide.yaml").string()));
  }
}

// A value with a '/' is a path, found or not: it is returned as given and
// HandModel::fromFile() reports it.
TEST(HandLookup, APathIsItself) {
  EXPECT_EQ(resolveHandFile("./no_such_hand.yaml"), "./no_such_hand.yaml");
  const std::string own = (kHands / "three_finger.yaml").string();
  EXPECT_EQ(resolveHandFile(own), own);
  EXPECT_THROW(loadHandByNameOrFile("./no_such_hand.yaml"), std::runtime_error);
}

// An unknown name says so and lists the shipped names.
TEST(HandLookup, AnUnknownNameListsTheShippedOnes) {
  const std::string message = errorOf("no_such_hand");
  EXPECT_EQ(message.rfind("hand file 'no_such_hand' does not exist, and no shipped hand has "
                          "that name (shipped hands in ",
                          0),
            0u)
      << message;
  for (const char* name : {"parallel", "parallel_wide", "three_finger", "polygon_example"}) {
    EXPECT_NE(message.find(name), std::string::npos) << name << ": " << message;
  }
  EXPECT_NE(message.find("; give a path to a hand YAML file or one of those names"),
            std::string::npos)
      << message;
}

}  // namespace
