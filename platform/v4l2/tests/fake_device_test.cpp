// The V4L2 driver against the in-memory fake device: every pixel format bit-exactly, RGB-D pairing,
// and each fault's reported outcome.
#include <cerrno>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "test_images.hpp"
#include "tissuetrack/v4l2/discovery.hpp"
#include "tissuetrack/v4l2/fake_device.hpp"
#include "tissuetrack/v4l2/spec.hpp"
#include "tissuetrack/v4l2/v4l2_source.hpp"

namespace tt::v4l2 {
namespace {

using frame::ReadStatus;

constexpr int kW = 64;
constexpr int kH = 48;

CameraConfig fast_config() {
  CameraConfig c;
  c.source_file = "test.yaml";
  c.read_timeout_ns = 2'000'000'000;  // read() returns as soon as a frame is there
  c.poll_timeout_ns = 20'000'000;
  c.stall_timeout_ns = 200'000'000;
  c.retry_initial_ns = 10'000'000;
  c.retry_max_ns = 40'000'000;
  c.pairing_tolerance_ns = 5'000'000;
  c.buffer_count = 3;
  c.calibration.colour = nominal_intrinsics(kW, kH);
  c.calibration.depth = c.calibration.colour;
  return c;
}

NodeConfig node(const std::string& path, PixelFormat f) {
  NodeConfig n;
  n.device = path;
  n.format = f;
  n.width_px = kW;
  n.height_px = kH;
  return n;
}

std::shared_ptr<FakeCamera> fake(const std::string& path, std::vector<std::uint32_t> codes, std::uint32_t pad = 0,
                                 std::uint32_t force = 0) {
  FakeCamera::Options o;
  o.path = path;
  for (auto c : codes) o.formats.push_back(FakeFormat{c, kW, kH, {30, 15}});
  o.row_padding_bytes = pad;
  o.force_fourcc = force;
  return std::make_shared<FakeCamera>(o);
}

// A colour-only source on one fake camera.
struct ColourRig {
  std::shared_ptr<FakeCamera> cam;
  std::unique_ptr<V4l2Source> source;
  frame::RgbdFrame frame;
  ColourRig(PixelFormat f, std::uint32_t pad = 0, std::uint32_t force = 0, bool strict = false) {
    cam = fake("/dev/video0", {to_fourcc(f)}, pad, force);
    CameraConfig c = fast_config();
    c.colour = node("/dev/video0", f);
    c.strict_format = strict;
    c.calibration.colour = nominal_intrinsics(kW, kH);
    source = std::make_unique<V4l2Source>(c, cam->factory(), cam->factory());
    frame.allocate(kW, kH);
  }
};

// Reads until `want` or a deadline (the source's own timeouts bound each call).
ReadStatus read_until(V4l2Source& s, frame::RgbdFrame& f, ReadStatus want, int max_calls = 200) {
  ReadStatus last = ReadStatus::kNotReady;
  for (int i = 0; i < max_calls; ++i) {
    last = s.read(f);
    if (last == want) return last;
  }
  return last;
}

std::vector<std::uint8_t> mjpg_of(unsigned seed, int w = kW, int h = kH) {
  cv::Mat img(h, w, CV_8UC3);
  const auto bytes = test::random_bytes(static_cast<std::size_t>(w * h * 3), seed);
  std::copy(bytes.begin(), bytes.end(), img.data);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 0);  // something a JPEG would carry
  std::vector<std::uint8_t> jpg;
  cv::imencode(".jpg", img, jpg);
  return jpg;
}

struct FormatCase {
  PixelFormat format;
  int bpp;
};

class EveryColourFormat : public ::testing::TestWithParam<FormatCase> {};

TEST_P(EveryColourFormat, FrameArrivesBitExactWithTimestamp) {
  const auto [format, bpp] = GetParam();
  ColourRig rig(format, 8);
  rig.source->open();
  rig.source->start();
  const std::size_t stride = static_cast<std::size_t>(kW * bpp + 8);
  std::vector<std::uint8_t> raw;
  std::vector<std::uint8_t> want;
  if (format == PixelFormat::kMjpg) {
    raw = mjpg_of(21);
    cv::Mat ref = cv::imdecode(raw, cv::IMREAD_COLOR);
    want.assign(ref.data, ref.data + ref.total() * 3);
  } else {
    raw = test::random_bytes(stride * kH, 21);
    if (format == PixelFormat::kYuyv) want = test::ref_yuyv(raw, stride, kW, kH);
    if (format == PixelFormat::kRgb24) want = test::ref_packed(raw, stride, kW, kH, 3, {2, 1, 0});
    if (format == PixelFormat::kBgr24) want = test::ref_packed(raw, stride, kW, kH, 3, {0, 1, 2});
    if (format == PixelFormat::kGrey) want = test::ref_packed(raw, stride, kW, kH, 1, {0, 0, 0});
  }
  rig.cam->push_frame(raw, 5'000'123'000);
  ASSERT_EQ(rig.source->read(rig.frame), ReadStatus::kFrame) << rig.source->health().last_error;
  EXPECT_EQ(rig.frame.bgr, want);
  EXPECT_EQ(rig.frame.capture_time_ns, 5'000'123'000);
  EXPECT_DOUBLE_EQ(rig.frame.stamp_s, 5.000123);
  EXPECT_EQ(rig.frame.sequence, 0U);
  EXPECT_TRUE(std::isnan(rig.frame.depth_m[0]));
  // A second frame replaces the first and bumps the sequence.
  rig.cam->push_frame(format == PixelFormat::kMjpg ? mjpg_of(22) : test::random_bytes(stride * kH, 22), 5'033'000'000);
  ASSERT_EQ(rig.source->read(rig.frame), ReadStatus::kFrame);
  EXPECT_EQ(rig.frame.sequence, 1U);
  EXPECT_NE(rig.frame.bgr, want);
  const auto h = rig.source->health();
  EXPECT_EQ(h.delivered, 2U);
  EXPECT_EQ(h.dropped, 0U);
}

INSTANTIATE_TEST_SUITE_P(Formats, EveryColourFormat,
                         ::testing::Values(FormatCase{PixelFormat::kYuyv, 2}, FormatCase{PixelFormat::kRgb24, 3},
                                           FormatCase{PixelFormat::kBgr24, 3}, FormatCase{PixelFormat::kGrey, 1},
                                           FormatCase{PixelFormat::kMjpg, 0}),
                         [](const auto& info) { return std::string(name_of(info.param.format)); });

TEST(FakeDevice, DepthOnlyZ16InMetres) {
  auto cam = fake("/dev/video2", {kFourccZ16}, 4);
  CameraConfig c = fast_config();
  c.depth = node("/dev/video2", PixelFormat::kZ16);
  c.depth_units_per_m = 1000.0;
  c.calibration.depth = nominal_intrinsics(kW, kH);
  c.calibration.colour = c.calibration.depth;
  V4l2Source s(c, cam->factory(), cam->factory());
  s.open();
  EXPECT_EQ(s.intrinsics().depth_scale_units_per_m, 1000.0);
  s.start();
  const std::size_t stride = kW * 2 + 4;
  const auto raw = test::random_bytes(stride * kH, 31);
  cam->push_frame(raw, 7'000'000'000);
  frame::RgbdFrame f;
  f.allocate(kW, kH);
  ASSERT_EQ(s.read(f), ReadStatus::kFrame);
  const auto ref = test::ref_z16(raw, stride, kW, kH, 1000.0);
  for (std::size_t i = 0; i < ref.size(); ++i) ASSERT_TRUE(test::same_depth(f.depth_m[i], ref[i])) << i;
  EXPECT_EQ(f.bgr, std::vector<std::uint8_t>(kW * kH * 3, 0));
}

struct RgbdRig {
  std::shared_ptr<FakeCamera> colour = fake("/dev/video4", {kFourccYuyv});
  std::shared_ptr<FakeCamera> depth = fake("/dev/video2", {kFourccZ16});
  std::unique_ptr<V4l2Source> source;
  frame::RgbdFrame frame;
  RgbdRig() {
    CameraConfig c = fast_config();
    c.colour = node("/dev/video4", PixelFormat::kYuyv);
    c.depth = node("/dev/video2", PixelFormat::kZ16);
    c.calibration.colour = nominal_intrinsics(kW, kH);
    c.calibration.depth = c.calibration.colour;
    source = std::make_unique<V4l2Source>(c, colour->factory(), depth->factory());
    frame.allocate(kW, kH);
    source->open();
    source->start();
  }
};

TEST(FakeDevice, RgbdPairsByTimestampAndDropsTheUnpairable) {
  RgbdRig rig;
  const auto c1 = test::random_bytes(kW * kH * 2, 41);
  const auto d1 = test::random_bytes(kW * kH * 2, 42);
  rig.colour->push_frame(c1, 1'000'000'000);
  rig.depth->push_frame(d1, 1'002'000'000);  // 2 ms apart, tolerance 5 ms
  ASSERT_EQ(rig.source->read(rig.frame), ReadStatus::kFrame);
  EXPECT_EQ(rig.frame.capture_time_ns, 1'000'000'000);  // colour leads
  EXPECT_EQ(rig.frame.bgr, test::ref_yuyv(c1, kW * 2, kW, kH));
  const auto dref = test::ref_z16(d1, kW * 2, kW, kH, 1000.0);
  for (std::size_t i = 0; i < dref.size(); ++i) ASSERT_TRUE(test::same_depth(rig.frame.depth_m[i], dref[i]));

  // Depth 500 ms older than colour: it can never pair, so it is dropped and reported.
  rig.colour->push_frame(c1, 2'000'000'000);
  rig.depth->push_frame(d1, 1'500'000'000);
  EXPECT_EQ(rig.source->read(rig.frame), ReadStatus::kDropped);
  EXPECT_EQ(rig.source->health().dropped, 1U);
  rig.depth->push_frame(d1, 2'003'000'000);
  ASSERT_EQ(rig.source->read(rig.frame), ReadStatus::kFrame);
  EXPECT_EQ(rig.frame.capture_time_ns, 2'000'000'000);
  EXPECT_EQ(rig.frame.sequence, 1U);
}

TEST(FakeDevice, NothingNewIsNotReadyAfterTheTimeout) {
  ColourRig rig(PixelFormat::kYuyv);
  CameraConfig c = rig.source->config();
  c.read_timeout_ns = 1'000'000;
  rig.source = std::make_unique<V4l2Source>(c, rig.cam->factory(), rig.cam->factory());
  rig.source->open();
  rig.source->start();
  EXPECT_EQ(rig.source->read(rig.frame), ReadStatus::kNotReady);
}

TEST(Faults, EagainIsRetriedSilently) {
  ColourRig rig(PixelFormat::kYuyv);
  rig.source->open();
  rig.source->start();
  rig.cam->push_error(EAGAIN);
  rig.cam->push_frame(test::random_bytes(kW * kH * 2, 51), 1'000'000);
  EXPECT_EQ(rig.source->read(rig.frame), ReadStatus::kFrame);
  const auto h = rig.source->health();
  EXPECT_EQ(h.dropped, 0U);
  EXPECT_STREQ(h.last_error, "");
}

TEST(Faults, EioDropsOneFrameAndTheStreamGoesOn) {
  ColourRig rig(PixelFormat::kYuyv);
  rig.source->open();
  rig.source->start();
  rig.cam->push_error(EIO);
  EXPECT_EQ(rig.source->read(rig.frame), ReadStatus::kDropped);
  auto h = rig.source->health();
  EXPECT_EQ(h.dropped, 1U);
  EXPECT_NE(std::string(h.last_error).find("EIO"), std::string::npos) << h.last_error;
  rig.cam->push_frame(test::random_bytes(kW * kH * 2, 52), 2'000'000);
  EXPECT_EQ(rig.source->read(rig.frame), ReadStatus::kFrame);
  EXPECT_EQ(rig.source->health().reconnects, 0U);
}

TEST(Faults, DisconnectIsReportedAndReconnectedWithBackoff) {
  ColourRig rig(PixelFormat::kYuyv);
  rig.source->open();
  rig.source->start();
  rig.cam->push_frame(test::random_bytes(kW * kH * 2, 53), 1'000'000);
  ASSERT_EQ(rig.source->read(rig.frame), ReadStatus::kFrame);
  rig.cam->unplug();
  EXPECT_EQ(read_until(*rig.source, rig.frame, ReadStatus::kFailed), ReadStatus::kFailed);
  auto h = rig.source->health();
  EXPECT_NE(std::string(h.last_error).find("ENODEV"), std::string::npos) << h.last_error;
  EXPECT_EQ(h.reconnects, 0U);
  rig.cam->plug();
  const auto raw = test::random_bytes(kW * kH * 2, 54);
  rig.cam->push_frame(raw, 9'000'000);
  ASSERT_EQ(read_until(*rig.source, rig.frame, ReadStatus::kFrame), ReadStatus::kFrame);
  EXPECT_EQ(rig.frame.bgr, test::ref_yuyv(raw, kW * 2, kW, kH));
  h = rig.source->health();
  EXPECT_EQ(h.reconnects, 1U);
  EXPECT_GE(rig.cam->opens(), 2);
  EXPECT_EQ(rig.frame.sequence, 1U);
}

TEST(Faults, EnodevFromDqbufReconnects) {
  ColourRig rig(PixelFormat::kYuyv);
  rig.source->open();
  rig.source->start();
  rig.cam->push_error(ENODEV);
  rig.cam->push_frame(test::random_bytes(kW * kH * 2, 55), 1'000'000);
  ASSERT_EQ(read_until(*rig.source, rig.frame, ReadStatus::kFrame), ReadStatus::kFrame);
  EXPECT_EQ(rig.source->health().reconnects, 1U);
  EXPECT_EQ(rig.cam->stream_ons(), 2);
}

TEST(Faults, StallIsReportedAndTheStreamRestarted) {
  ColourRig rig(PixelFormat::kYuyv);
  rig.source->open();
  rig.source->start();
  // Nothing pushed: after stall_timeout (200 ms) the node gives up on the stream.
  EXPECT_EQ(read_until(*rig.source, rig.frame, ReadStatus::kFailed), ReadStatus::kFailed);
  EXPECT_NE(std::string(rig.source->health().last_error).find("stalled"), std::string::npos)
      << rig.source->health().last_error;
  rig.cam->push_frame(test::random_bytes(kW * kH * 2, 56), 3'000'000);
  ASSERT_EQ(read_until(*rig.source, rig.frame, ReadStatus::kFrame), ReadStatus::kFrame);
  EXPECT_GE(rig.source->health().reconnects, 1U);
  EXPECT_GE(rig.cam->stream_ons(), 2);
}

TEST(Faults, ShortBufferIsDropped) {
  ColourRig rig(PixelFormat::kYuyv);
  rig.source->open();
  rig.source->start();
  rig.cam->push_frame(test::random_bytes(kW * kH * 2, 57), 1'000'000, kW * kH);  // half a frame
  EXPECT_EQ(rig.source->read(rig.frame), ReadStatus::kDropped);
  auto h = rig.source->health();
  EXPECT_EQ(h.dropped, 1U);
  EXPECT_EQ(h.delivered, 0U);
  EXPECT_NE(std::string(h.last_error).find("short buffer: 3072 bytes"), std::string::npos) << h.last_error;
  rig.cam->push_frame(test::random_bytes(kW * kH * 2, 58), 2'000'000);
  EXPECT_EQ(rig.source->read(rig.frame), ReadStatus::kFrame);
}

TEST(Faults, DriverErrorFlagIsDropped) {
  ColourRig rig(PixelFormat::kGrey);
  rig.source->open();
  rig.source->start();
  rig.cam->push_frame(test::random_bytes(kW * kH, 59), 1'000'000, std::nullopt, true);
  EXPECT_EQ(rig.source->read(rig.frame), ReadStatus::kDropped);
  EXPECT_NE(std::string(rig.source->health().last_error).find("V4L2_BUF_FLAG_ERROR"), std::string::npos);
}

TEST(Faults, CorruptOrWrongSizedMjpgIsDropped) {
  ColourRig rig(PixelFormat::kMjpg);
  rig.source->open();
  rig.source->start();
  rig.cam->push_frame(test::random_bytes(500, 60), 1'000'000);  // no JPEG start marker
  EXPECT_EQ(rig.source->read(rig.frame), ReadStatus::kDropped);
  EXPECT_NE(std::string(rig.source->health().last_error).find("no JPEG start marker"), std::string::npos);
  // A valid JPEG of another size would make imdecode reallocate; refused instead.
  rig.cam->push_frame(mjpg_of(61, kW / 2, kH / 2), 2'000'000);
  EXPECT_EQ(rig.source->read(rig.frame), ReadStatus::kDropped);
  EXPECT_NE(std::string(rig.source->health().last_error).find("did not decode to 64x48 (got 32x24)"),
            std::string::npos)
      << rig.source->health().last_error;
  // And the slots still decode in place afterwards.
  const auto jpg = mjpg_of(62);
  rig.cam->push_frame(jpg, 3'000'000);
  ASSERT_EQ(rig.source->read(rig.frame), ReadStatus::kFrame);
  cv::Mat ref = cv::imdecode(jpg, cv::IMREAD_COLOR);
  EXPECT_EQ(rig.frame.bgr, std::vector<std::uint8_t>(ref.data, ref.data + ref.total() * 3));
  EXPECT_EQ(rig.source->health().dropped, 2U);
}

TEST(Faults, OtherColourFormatIsConvertedUnlessStrict) {
  // Asked for YUYV, the driver only does RGB24.
  ColourRig rig(PixelFormat::kYuyv, 0, kFourccRgb24);
  rig.cam = fake("/dev/video0", {kFourccRgb24}, 0, kFourccRgb24);
  CameraConfig c = rig.source->config();
  rig.source = std::make_unique<V4l2Source>(c, rig.cam->factory(), rig.cam->factory());
  rig.source->open();
  EXPECT_NE(rig.source->negotiated().find("driver chose RGB24 instead of YUYV"), std::string::npos)
      << rig.source->negotiated();
  rig.source->start();
  const auto raw = test::random_bytes(kW * kH * 3, 63);
  rig.cam->push_frame(raw, 1'000'000);
  ASSERT_EQ(rig.source->read(rig.frame), ReadStatus::kFrame);
  EXPECT_EQ(rig.frame.bgr, test::ref_packed(raw, kW * 3, kW, kH, 3, {2, 1, 0}));

  rig.source.reset();  // the node is busy while the first source streams (EBUSY)
  c.strict_format = true;
  V4l2Source strict(c, rig.cam->factory(), rig.cam->factory());
  try {
    strict.open();
    FAIL() << "strict_format accepted another format";
  } catch (const frame::SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("asked for YUYV 64x48, the driver set RGB3 64x48"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("/dev/video0"), std::string::npos);
  }
}

TEST(Faults, DepthNodeThatIsNotZ16IsRefused) {
  auto cam = fake("/dev/video2", {kFourccYuyv}, 0, kFourccYuyv);
  CameraConfig c = fast_config();
  c.depth = node("/dev/video2", PixelFormat::kZ16);
  c.calibration.depth = nominal_intrinsics(kW, kH);
  V4l2Source s(c, cam->factory(), cam->factory());
  try {
    s.open();
    FAIL();
  } catch (const frame::SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("depth needs Z16"), std::string::npos) << e.what();
  }
}

TEST(Faults, UnknownFormatOrSizeIsRefused) {
  auto cam = fake("/dev/video0", {fourcc('N', 'V', '1', '2')});
  CameraConfig c = fast_config();
  c.colour = node("/dev/video0", PixelFormat::kYuyv);
  V4l2Source s(c, cam->factory(), cam->factory());
  EXPECT_THROW(s.open(), frame::SourceError);

  FakeCamera::Options o;
  o.formats.push_back(FakeFormat{kFourccYuyv, 320, 240, {30}});
  auto small = std::make_shared<FakeCamera>(o);
  V4l2Source t(c, small->factory(), small->factory());
  try {
    t.open();
    FAIL();
  } catch (const frame::SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("asked for YUYV 64x48, the driver set YUYV 320x240"), std::string::npos)
        << e.what();
  }
}

TEST(Faults, MissingDeviceIsAClearError) {
  auto cam = fake("/dev/video0", {kFourccYuyv});
  CameraConfig c = fast_config();
  c.colour = node("/dev/video9", PixelFormat::kYuyv);
  V4l2Source s(c, cam->factory(), cam->factory());
  try {
    s.open();
    FAIL();
  } catch (const frame::SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/video9"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos) << e.what();
  }
}

TEST(Faults, WrongSizedFrameIsFailedNotACrash) {
  ColourRig rig(PixelFormat::kYuyv);
  rig.source->open();
  frame::RgbdFrame small;
  small.allocate(8, 8);
  EXPECT_EQ(rig.source->read(small), ReadStatus::kFailed);
  EXPECT_NE(std::string(rig.source->health().last_error).find("not allocated"), std::string::npos);
}

TEST(FakeDevice, CalibrationOfAnotherSizeIsRefused) {
  auto cam = fake("/dev/video0", {kFourccYuyv});
  CameraConfig c = fast_config();
  c.colour = node("/dev/video0", PixelFormat::kYuyv);
  c.calibration.colour = nominal_intrinsics(640, 480);
  c.calibration_file = "camera.yaml";
  V4l2Source s(c, cam->factory(), cam->factory());
  try {
    s.open();
    FAIL();
  } catch (const frame::SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("streams 64x48 but the calibration camera.yaml is for 640x480"),
              std::string::npos)
        << e.what();
  }
}

TEST(FakeDevice, RegisteredRgbdThroughTheSource) {
  // Depth camera 0.05 m left of the colour camera, same intrinsics: a flat wall at 1.25 m shows up
  // shifted by 2 px (50 px * 0.05 / 1.25) in the delivered frame.
  auto colour = fake("/dev/video4", {kFourccYuyv});
  auto depth = fake("/dev/video2", {kFourccZ16});
  CameraConfig c = fast_config();
  c.colour = node("/dev/video4", PixelFormat::kYuyv);
  c.depth = node("/dev/video2", PixelFormat::kZ16);
  c.calibration.present = true;
  c.calibration.colour = nominal_intrinsics(kW, kH);
  c.calibration.colour.fx_px = c.calibration.colour.fy_px = 50.0;
  c.calibration.depth = c.calibration.colour;
  c.calibration.depth_to_colour.translation_m = {0.05, 0.0, 0.0};
  c.calibration.depth_to_colour.identity = false;
  V4l2Source s(c, colour->factory(), depth->factory());
  s.open();
  s.start();
  std::vector<std::uint8_t> wall(kW * kH * 2);
  for (std::size_t i = 0; i < wall.size(); i += 2) {
    wall[i] = 1250 & 0xFF;
    wall[i + 1] = 1250 >> 8;
  }
  colour->push_frame(test::random_bytes(kW * kH * 2, 70), 1'000'000'000);
  depth->push_frame(wall, 1'001'000'000);
  frame::RgbdFrame f;
  f.allocate(kW, kH);
  ASSERT_EQ(s.read(f), ReadStatus::kFrame);
  for (int v = 0; v < kH; ++v) {
    EXPECT_TRUE(std::isnan(f.depth_m[static_cast<std::size_t>(v * kW + 1)]));
    EXPECT_EQ(f.depth_m[static_cast<std::size_t>(v * kW + 2)], 1.25F);
    EXPECT_EQ(f.depth_m[static_cast<std::size_t>(v * kW + kW - 1)], 1.25F);
  }
}

TEST(Spec, BareDevicePathsAreProbed) {
  FakeCamera::Options o;
  o.path = "/dev/video2";
  o.formats = {FakeFormat{kFourccZ16, 848, 480, {90, 30}}, FakeFormat{kFourccZ16, 640, 480, {30}}};
  auto depth = std::make_shared<FakeCamera>(o);
  const CameraConfig d = config_for_devices({"/dev/video2"}, depth->factory());
  EXPECT_EQ(d.depth.device, "/dev/video2");
  EXPECT_FALSE(d.colour.used());
  EXPECT_EQ(d.depth.width_px, 640);
  EXPECT_EQ(d.depth.fps, 30.0);

  o.path = "/dev/video0";
  o.formats = {FakeFormat{kFourccMjpg, 1280, 720, {30}}, FakeFormat{kFourccYuyv, 1280, 720, {10, 5}}};
  auto webcam = std::make_shared<FakeCamera>(o);
  const CameraConfig w = config_for_devices({"/dev/video0"}, webcam->factory());
  EXPECT_EQ(w.colour.format, PixelFormat::kYuyv);
  EXPECT_EQ(w.colour.width_px, 1280);
  EXPECT_EQ(w.colour.fps, 10.0);
  EXPECT_THROW(static_cast<void>(config_for_devices({"/dev/video5"}, webcam->factory())), frame::SourceError);
  EXPECT_THROW(static_cast<void>(make_source("/nonexistent/camera.yaml")), frame::SourceError);
}

TEST(Discovery, ListsFormatsSizesAndRates) {
  FakeCamera::Options o;
  o.card = "Intel(R) RealSense(TM) Depth Camera 435";
  o.driver = "uvcvideo";
  o.bus = "usb-0000:00:14.0-1";
  o.formats = {FakeFormat{kFourccZ16, 848, 480, {90, 30}}, FakeFormat{kFourccZ16, 640, 480, {30}},
               FakeFormat{fourcc('N', 'V', '1', '2'), 640, 480, {30}}};
  auto cam = std::make_shared<FakeCamera>(o);
  const auto devices = list_devices({"/dev/video0", "/dev/video7"}, cam->factory());
  ASSERT_EQ(devices.size(), 2U);
  const auto& d = devices[0];
  EXPECT_EQ(d.driver, "uvcvideo");
  EXPECT_EQ(d.card, o.card.substr(0, 31));  // v4l2_capability.card is 32 bytes
  EXPECT_TRUE(d.capture);
  EXPECT_TRUE(d.streaming);
  ASSERT_EQ(d.formats.size(), 2U);
  EXPECT_EQ(d.formats[0].fourcc, kFourccZ16);
  EXPECT_TRUE(d.formats[0].supported);
  EXPECT_FALSE(d.formats[1].supported);
  ASSERT_EQ(d.formats[0].sizes.size(), 2U);
  EXPECT_EQ(d.formats[0].sizes[0].width_px, 848);
  EXPECT_EQ(d.formats[0].sizes[0].fps, (std::vector<double>{90.0, 30.0}));
  EXPECT_FALSE(devices[1].error.empty());
  std::ostringstream out;
  print_devices(out, devices);
  EXPECT_NE(out.str().find("848x480 @ 90 30 fps"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("NV12 'NV12' (not supported"), std::string::npos);
  EXPECT_NE(out.str().find("not supported"), std::string::npos);
  std::ostringstream none;
  print_devices(none, {});
  EXPECT_NE(none.str().find("No V4L2 video devices"), std::string::npos);
}

}  // namespace
}  // namespace tt::v4l2
