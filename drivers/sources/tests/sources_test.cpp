#include "tissuetrack/sources/sources.hpp"

#include <gtest/gtest.h>

#include <functional>

namespace tt::sources {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const frame::SourceError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Sources, ReplayIsBuiltFromItsSpec) {
  const auto s = make_source("replay:/data/rec1", {});
  EXPECT_EQ(s->describe(), "replay:/data/rec1");
  // Opening it reports the missing directory by name.
  EXPECT_NE(error_of([] { (void)open_source("replay:/nonexistent/rec", {}); }).find("/nonexistent/rec"),
            std::string::npos);
}

TEST(Sources, CameraDriversAreRegisteredAndNameAMissingDevice) {
  const std::string e = error_of([] { (void)open_source("v4l2:/dev/tissuetrack-no-such-video", {}); });
  EXPECT_NE(e.find("/dev/tissuetrack-no-such-video"), std::string::npos) << e;
  EXPECT_EQ(e.find("not part of this build"), std::string::npos) << e;
}

TEST(Sources, BadSpecsListTheValidForms) {
  std::string e = error_of([] { (void)make_source("webcam:0", {}); });
  EXPECT_NE(e.find("unknown kind"), std::string::npos) << e;
  EXPECT_NE(e.find("replay:DIR"), std::string::npos) << e;
  EXPECT_NE(e.find("v4l2:DEVICE"), std::string::npos) << e;
  e = error_of([] { (void)make_source("replay:", {}); });
  EXPECT_NE(e.find("nothing after ':'"), std::string::npos) << e;
  e = error_of([] { (void)make_source("/data/rec1", {}); });
  EXPECT_NE(e.find("unknown kind"), std::string::npos) << e;
  EXPECT_FALSE(source_kinds().empty());
  for (const auto& k : source_kinds()) {
    if (k.make == nullptr) {
      e = error_of([&] { (void)make_source(std::string(k.scheme) + ":x", {}); });
      EXPECT_NE(e.find("not part of this build"), std::string::npos) << e;
    }
  }
}

}  // namespace
}  // namespace tt::sources
