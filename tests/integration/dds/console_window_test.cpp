// The console's real window under Xvfb, next to a node on a domain of its own: screenshots of the
// window (xwd) and the PNG frames it records are checked on their pixels: the bar in the published
// level's colour, the camera image present, every text inside the window, STALE as a banner.
// The keys are sent with xdotool. Without Xvfb, xwd or xdotool the tests that need them are
// skipped and say why (deploy/install-deps.sh installs them).
#include <poll.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sim_scene.hpp"
#include "two_process.hpp"
#include "xwd_image.hpp"

namespace fs = std::filesystem;
using namespace tt::dds_test;  // processes, polling, the scene and the xwd reader

namespace {

// As the console draws them (deploy/console/src/render.cpp); a test of its own colours would be
// no test, so they are written out here.
const std::map<int, cv::Scalar> kLevelBgr = {{1, {60, 180, 60}}, {2, {0, 220, 255}}, {3, {0, 140, 255}}, {4, {40, 40, 230}}};
const cv::Scalar kStaleBannerBgr{150, 40, 120};

std::optional<std::string> on_path(const std::string& tool) {
  std::istringstream path(std::getenv("PATH") ? std::getenv("PATH") : "");
  std::string dir;
  while (std::getline(path, dir, ':')) {
    const fs::path p = fs::path(dir) / tool;
    if (::access(p.c_str(), X_OK) == 0) return p.string();
  }
  return std::nullopt;
}

struct Box {
  cv::Rect rect;
  bool text = false;
  std::string content;
};

// A layout file the console writes next to each frame (window.tsv, frame_NNNNN.tsv).
struct Layout {
  cv::Size canvas;
  std::string header;
  std::multimap<std::string, Box> boxes;
  [[nodiscard]] const Box* find(const std::string& name) const {
    const auto it = boxes.find(name);
    return it == boxes.end() ? nullptr : &it->second;
  }
};

std::optional<Layout> read_layout(const fs::path& file) {
  std::istringstream in(slurp(file));
  std::string line;
  Layout l;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string name, x, y, w, h, text, content;
    if (!std::getline(ls, name, '\t') || !std::getline(ls, x, '\t') || !std::getline(ls, y, '\t') ||
        !std::getline(ls, w, '\t') || !std::getline(ls, h, '\t') || !std::getline(ls, text, '\t')) {
      return std::nullopt;
    }
    std::getline(ls, content);
    const cv::Rect r{std::stoi(x), std::stoi(y), std::stoi(w), std::stoi(h)};
    if (name == "canvas") {
      l.canvas = r.size();
      l.header = content;
    } else {
      l.boxes.emplace(name, Box{r, text == "1", content});
    }
  }
  if (l.canvas.area() == 0) return std::nullopt;
  return l;
}

double distance(const cv::Scalar& a, const cv::Scalar& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

cv::Scalar mean_inside(const cv::Mat& img, cv::Rect r) {
  const int m = std::max(1, std::min(r.width, r.height) / 4);  // away from frame lines and edges
  return cv::mean(img(cv::Rect(r.x + m, r.y + m, r.width - 2 * m, r.height - 2 * m) & cv::Rect({}, img.size())));
}

// Where a model point lands in the window's camera image: the scene's camera (sim_scene.hpp:
// 0.35 m above the model at (0.01, -0.02), looking down, fx = fy = 200 px, centre (80, 60), no
// distortion), scaled from the 160x120 image to the image's rectangle in the window.
cv::Point2d on_camera(const Box& camera, double x, double y, double z) {
  const double cx = x - 0.01, cy = -(y + 0.02), cz = 0.35 - z;
  const double u = 80.0 + kCameraFocalPx * cx / cz, v = 60.0 + kCameraFocalPx * cy / cz;
  return {camera.rect.x + u * camera.rect.width / 160.0, camera.rect.y + v * camera.rect.height / 120.0};
}

// The tool's steel grey, shaded: no channel far from the others, neither dark nor tissue-coloured.
bool tool_grey(const cv::Scalar& c) {
  const double hi = std::max({c[0], c[1], c[2]}), lo = std::min({c[0], c[1], c[2]});
  return hi - lo < 50.0 && (c[0] + c[1] + c[2]) / 3.0 > 55.0;
}

cv::Scalar mean_around(const cv::Mat& img, cv::Point2d at, int half) {
  const cv::Rect r{static_cast<int>(std::lround(at.x)) - half, static_cast<int>(std::lround(at.y)) - half, 2 * half + 1,
                   2 * half + 1};
  return cv::mean(img(r & cv::Rect({}, img.size())));
}

// The tool over the camera image, where the ToolPose of the image's frame and the image's camera
// pose put it: steel grey on its axis just above the head (the shaft rises from there towards the
// camera), and not at 20 mm beside its axis, on the side away from the shaft.
void expect_tool_on_camera(const cv::Mat& img, const Layout& l, const std::string& what) {
  const Box* camera = l.find("camera");
  const Box* tool = l.find("tool_on_camera");
  ASSERT_NE(camera, nullptr) << what;
  ASSERT_NE(tool, nullptr) << what << ": no tool drawn over the camera image";
  ASSERT_EQ(tool->content.rfind("frame ", 0), 0U) << what << ": " << tool->content;
  const std::uint64_t k = std::stoull(tool->content.substr(6));
  const double x = press_x_m(k), tip_z = -depth_m(k);
  const cv::Point2d axis = on_camera(*camera, x, 0.0, tip_z + kToolHeadLengthM + 0.002);
  const cv::Point2d beside = on_camera(*camera, x, -0.02, tip_z);
  EXPECT_TRUE(tool->rect.contains(cv::Point(axis))) << what << ": the tool is drawn at " << tool->rect << ", its axis projects to " << axis;
  const int half = std::max(1, camera->rect.width / 160);  // one image pixel
  const cv::Scalar on_axis = mean_around(img, axis, half);
  EXPECT_TRUE(tool_grey(on_axis)) << what << ": not the tool's grey where its axis projects (" << axis << "): " << on_axis;
  const cv::Scalar off_axis = mean_around(img, beside, half);
  EXPECT_FALSE(tool_grey(off_axis)) << what << ": the tool's grey 20 mm beside its axis (" << beside << "): " << off_axis;
}

// What the surgeon must see in a frame of a node publishing `level` with a camera image.
void expect_level_and_camera(const cv::Mat& img, const Layout& l, int level, const std::string& what) {
  ASSERT_EQ(img.size(), l.canvas) << what << ": the frame is drawn at the window's size";
  const Box* current = l.find("bar_current");
  ASSERT_NE(current, nullptr) << what << ": no level on the bar (" << l.header << ")";
  EXPECT_LT(distance(mean_inside(img, current->rect), kLevelBgr.at(level)), 25.0) << what << ": bar colour";
  const Box* bar = l.find("bar");
  ASSERT_NE(bar, nullptr);
  for (const auto& [other, bgr] : kLevelBgr) {
    if (other == level) continue;
    // The other segments are dimmed: the bar does not also say another level.
    const int seg = bar->rect.width / 4;
    const cv::Rect r{bar->rect.x + (other - 1) * seg, bar->rect.y, seg, bar->rect.height};
    EXPECT_GT(distance(mean_inside(img, r), bgr), 60.0) << what << ": segment " << other << " lit";
  }
  const Box* camera = l.find("camera");
  ASSERT_NE(camera, nullptr) << what << ": no camera image drawn";
  const cv::Scalar cam_bgr(kCameraBgr[0], kCameraBgr[1], kCameraBgr[2]);
  // The top right of the image: away from the surface inset (bottom left) and the legend.
  const cv::Rect corner{camera->rect.x + camera->rect.width * 3 / 4, camera->rect.y + 4, camera->rect.width / 4 - 8,
                        camera->rect.height / 4};
  EXPECT_LT(distance(cv::mean(img(corner)), cam_bgr), 12.0) << what << ": camera image not on the pixels";
  // The surface over the image, where the published calibration and pose put it: the 8 cm patch
  // projects to about (52..97, 26..72) of the 160x120 image. Near its corner the tissue is at rest,
  // drawn in viridis' dark end, which no camera pixel here has.
  EXPECT_NE(l.find("surface_on_camera"), nullptr) << what << ": the surface is not drawn over the camera image";
  const double sx = camera->rect.width / 160.0, sy = camera->rect.height / 120.0;
  const cv::Rect patch_corner{camera->rect.x + static_cast<int>(56 * sx), camera->rect.y + static_cast<int>(30 * sy),
                              std::max(2, static_cast<int>(6 * sx)), std::max(2, static_cast<int>(6 * sy))};
  EXPECT_GT(distance(cv::mean(img(patch_corner)), cam_bgr), 60.0) << what << ": no surface colours where the patch projects";
  // Outside the patch (left of it, at its height) the image is untouched.
  const cv::Rect beside{camera->rect.x + static_cast<int>(20 * sx), camera->rect.y + static_cast<int>(45 * sy),
                        std::max(2, static_cast<int>(10 * sx)), std::max(2, static_cast<int>(10 * sy))};
  EXPECT_LT(distance(cv::mean(img(beside)), cam_bgr), 12.0) << what << ": the overlay covers more than the patch";
  expect_tool_on_camera(img, l, what);
  const cv::Rect window({}, img.size());
  int texts = 0;
  for (const auto& [name, b] : l.boxes) {
    if (!b.text) continue;
    ++texts;
    EXPECT_EQ(b.rect & window, b.rect) << what << ": text '" << name << "' leaves the window";
    // Ink in the box: the text is really there, drawn where the layout says.
    cv::Mat grey, ink;
    cv::cvtColor(img(b.rect & window), grey, cv::COLOR_BGR2GRAY);
    cv::threshold(grey, ink, 110, 255, cv::THRESH_BINARY);
    EXPECT_GT(cv::countNonZero(ink), 0) << what << ": no text pixels in '" << name << "' (" << b.content << ")";
  }
  EXPECT_GE(texts, 6) << what;
}

class ConsoleWindow : public ::testing::Test {
 protected:
  void SetUp() override {
    unsetenv("CYCLONEDDS_URI");
    const auto xvfb = on_path("Xvfb");
    xwd_ = on_path("xwd").value_or("");
    if (!xvfb || xwd_.empty()) {
      GTEST_SKIP() << "SKIPPED: " << (!xvfb ? "Xvfb" : "xwd") << " is not installed (deploy/install-deps.sh installs xvfb and x11-apps)";
    }
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("tt_window_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // A display of this test's own: Xvfb picks a free number and writes it to the pipe.
    int fds[2] = {-1, -1};
    ASSERT_EQ(::pipe(fds), 0);
    xvfb_ = std::make_unique<Process>(std::vector<std::string>{*xvfb, "-displayfd", std::to_string(fds[1]), "-screen", "0",
                                                               "1280x1024x24", "-nolisten", "tcp"},
                                      dir_ / "xvfb.log");
    ::close(fds[1]);
    std::string number;
    pollfd pfd{fds[0], POLLIN, 0};
    const std::int64_t end = mono_ns() + 10'000'000'000;
    while (number.find('\n') == std::string::npos && mono_ns() < end) {
      if (::poll(&pfd, 1, 100) <= 0) continue;
      char buf[16];
      const ssize_t n = ::read(fds[0], buf, sizeof buf);
      if (n <= 0) break;  // Xvfb exited
      number.append(buf, static_cast<std::size_t>(n));
    }
    ::close(fds[0]);
    if (number.find('\n') == std::string::npos) {
      GTEST_SKIP() << "SKIPPED: Xvfb did not start: " << slurp(dir_ / "xvfb.log");
    }
    display_ = std::stoi(number);
    setenv("DISPLAY", (":" + std::to_string(display_)).c_str(), 1);
  }
  void TearDown() override {
    unsetenv("DISPLAY");
    if (xvfb_) {
      xvfb_->signal(SIGTERM);  // lets Xvfb remove its lock file and socket
      (void)xvfb_->wait_exit(5.0);
    }
    if (!HasFailure() && !dir_.empty()) fs::remove_all(dir_);
  }

  fs::path write_config(int domain) {
    const fs::path f = dir_ / "publish.yaml";
    std::ofstream(f) << "publish:\n"
                     << "  domain_id: " << domain << "\n"
                     << "  cyclonedds_config: " << TT_CYCLONE_XML << "\n"
                     << "  frame_period_s: 0.02\n"
                     << "  deadline_s: 0.2\n"
                     << "  liveliness_lease_s: 0.4\n"
                     << "  camera_image:\n    enabled: true\n    every_n_frames: 2\n";
    return f;
  }
  std::unique_ptr<Process> start_node(const fs::path& config, float force_n, bool tool_valid = true) {
    auto p = std::make_unique<Process>(
        std::vector<std::string>{TT_TEST_NODE, "--config", config.string(), "--vertices", "900", "--rate", "50", "--duration",
                                 "60", "--force", std::to_string(force_n), "--tool-valid", tool_valid ? "1" : "0",
                                 "--ready-file", (dir_ / "node.ready").string()},
        dir_ / "node.log");
    EXPECT_TRUE(wait_until([&] { return fs::exists(dir_ / "node.ready"); }, 10.0)) << slurp(dir_ / "node.log");
    return p;
  }
  std::unique_ptr<Process> start_console(const fs::path& config) {
    return std::make_unique<Process>(std::vector<std::string>{TT_CONSOLE_EXE, "console", "--config", config.string(), "--duration",
                                                              "60", "--size", "640x480", "--out", (dir_ / "out").string()},
                                     dir_ / "console.log");
  }
  // A screenshot of the console's window as the X server shows it; empty if there is none yet.
  cv::Mat screenshot() {
    const fs::path file = dir_ / "window.xwd";
    fs::remove(file);
    Process xwd({xwd_, "-silent", "-name", "tissuetrack console", "-out", file.string()}, dir_ / "xwd.log");
    if (xwd.wait_exit(10.0) != 0) return {};
    return read_xwd(file);
  }
  // The node holding `force_n` and the console on `domain`, once the window shows `element`.
  struct Running {
    std::unique_ptr<Process> node, console;
    cv::Mat shot;
    Layout layout;
  };
  void start_both(int domain, float force_n, const std::string& element) {
    const auto cfg = write_config(domain);
    running_.node = start_node(cfg, force_n);
    running_.console = start_console(cfg);
    ASSERT_TRUE(window_shows([&](const cv::Mat&, const Layout& l) { return l.find(element) != nullptr; }, 20.0,
                             running_.shot, running_.layout))
        << "the window never showed " << element << "\n" << slurp(dir_ / "console.log");
  }
  // Focuses the console's window and types `key` there, as the surgeon would.
  bool press(const std::string& key) {
    const auto xdotool = on_path("xdotool");
    if (!xdotool) return false;
    Process p({*xdotool, "search", "--name", "tissuetrack console", "windowfocus", "key", key}, dir_ / "xdotool.log");
    return p.wait_exit(10.0) == 0;
  }
  // In the test's directory (kept when it fails) and in $TT_CONSOLE_SHOTS_DIR when set (docs/console.md).
  void keep_screenshot(const cv::Mat& shot, const std::string& name) {
    cv::imwrite((dir_ / name).string(), shot);
    if (const char* docs = std::getenv("TT_CONSOLE_SHOTS_DIR"); docs != nullptr && docs[0] != '\0') {
      fs::create_directories(docs);
      EXPECT_TRUE(cv::imwrite((fs::path(docs) / name).string(), shot)) << docs;
    }
  }
  // Polls screenshots until the window shows a frame whose layout satisfies `wanted`.
  bool window_shows(const std::function<bool(const cv::Mat&, const Layout&)>& wanted, double timeout_s, cv::Mat& shot,
                    Layout& layout) {
    return wait_until(
        [&] {
          const auto l = read_layout(dir_ / "out" / "window.tsv");
          if (!l) return false;
          shot = screenshot();
          if (shot.empty()) return false;
          cv::Scalar mean, stddev;
          cv::meanStdDev(shot, mean, stddev);
          if (stddev[0] + stddev[1] + stddev[2] < 3.0) return false;  // mapped, not painted yet
          layout = *l;
          return wanted(shot, layout);
        },
        timeout_s);
  }

  fs::path dir_;
  std::string xwd_;
  int display_ = -1;
  std::unique_ptr<Process> xvfb_;
  Running running_;
};

TEST_F(ConsoleWindow, TheWindowShowsTheCameraImageAndThePublishedLevel) {
  const auto cfg = write_config(131);
  constexpr int kLevel = 3;  // 2.5 N: POTENTIAL_RISK in the scene's levels
  ASSERT_EQ(level_of(2.5F), kLevel);
  auto node = start_node(cfg, 2.5F);
  auto console = start_console(cfg);
  cv::Mat shot;
  Layout layout;
  const bool shown = window_shows(
      [&](const cv::Mat&, const Layout& l) { return l.header.find("level 3") != std::string::npos && l.find("camera"); }, 20.0,
      shot, layout);
  ASSERT_TRUE(shown) << "the window never showed level 3 with the camera image\n"
                     << slurp(dir_ / "console.log") << slurp(dir_ / "out" / "window.tsv");
  keep_screenshot(shot, "window_level3.png");
  expect_level_and_camera(shot, layout, kLevel, "window");

  // The recorded frames are the same view: the newest PNG with the camera image, checked the same way.
  ASSERT_TRUE(wait_until(
      [&] {
        for (int i = 0; fs::exists(dir_ / "out" / cv::format("frame_%05d.tsv", i)); ++i) {
          const auto l = read_layout(dir_ / "out" / cv::format("frame_%05d.tsv", i));
          if (l && l->find("camera") && l->header.find("level 3") != std::string::npos) return true;
        }
        return false;
      },
      10.0));
  for (int i = 0; fs::exists(dir_ / "out" / cv::format("frame_%05d.tsv", i)); ++i) {
    const auto l = read_layout(dir_ / "out" / cv::format("frame_%05d.tsv", i));
    if (!l || !l->find("camera") || l->header.find("level 3") == std::string::npos) continue;
    expect_level_and_camera(cv::imread((dir_ / "out" / cv::format("frame_%05d.png", i)).string()), *l, kLevel,
                            cv::format("frame_%05d.png", i));
    break;
  }
  console->signal(SIGINT);
  EXPECT_EQ(console->wait_exit(), 0) << slurp(dir_ / "console.log");
}

TEST_F(ConsoleWindow, NoToolIsDrawnWhenItsPoseIsNotValid) {
  const auto cfg = write_config(134);
  auto node = start_node(cfg, 1.5F, false);
  auto console = start_console(cfg);
  cv::Mat shot;
  Layout layout;
  ASSERT_TRUE(window_shows([](const cv::Mat&, const Layout& l) { return l.find("surface_on_camera") != nullptr; }, 20.0, shot,
                           layout))
      << slurp(dir_ / "console.log");
  EXPECT_EQ(layout.find("tool_on_camera"), nullptr) << "a tool drawn from a pose that is not valid";
  EXPECT_EQ(layout.find("tool"), nullptr) << "a tool in the 3D view from a pose that is not valid";
  // Where a valid pose would have put it (the press is at x 0..0.02 m), only the surface's colours.
  const Box* camera = layout.find("camera");
  ASSERT_NE(camera, nullptr);
  for (const double x : {0.0, 0.01, 0.02}) {
    const cv::Point2d axis = on_camera(*camera, x, 0.0, kToolHeadLengthM);
    EXPECT_FALSE(tool_grey(mean_around(shot, axis, 1))) << "tool grey at " << axis;
  }
  console->signal(SIGINT);
  EXPECT_EQ(console->wait_exit(), 0) << slurp(dir_ / "console.log");
}

TEST_F(ConsoleWindow, AStoppedNodeShowsTheStaleBannerWithinTheDeadline) {
  ASSERT_NO_FATAL_FAILURE(start_both(132, 0.5F, "bar_current"));
  auto& [node, console, shot, layout] = running_;
  const std::int64_t t_stop = mono_ns();
  node->signal(SIGSTOP);
  // The banner on the screen's pixels, not only in the layout: full width, in no level's colour.
  const auto banner_on_screen = [](const cv::Mat& img, const Layout& l) {
    const Box* b = l.find("banner");
    if (!b || l.find("banner_title") == nullptr || l.find("banner_title")->content != "STALE") return false;
    const cv::Rect strip{b->rect.x, b->rect.y, 4, b->rect.height};
    return distance(cv::mean(img(strip & cv::Rect({}, img.size()))), kStaleBannerBgr) < 12.0;
  };
  ASSERT_TRUE(window_shows(banner_on_screen, 5.0, shot, layout)) << slurp(dir_ / "out" / "window.tsv");
  const double after_s = static_cast<double>(mono_ns() - t_stop) * 1e-9;
  std::printf("STALE banner on the screen %.2f s after the node stopped (deadline 0.2 s)\n", after_s);
  // The DDS deadline, a frame of the console, and a screenshot or two.
  EXPECT_LT(after_s, 2.0);
  keep_screenshot(shot, "window_stale.png");
  const Box* banner = layout.find("banner");
  EXPECT_GE(banner->rect.width, shot.cols * 9 / 10);
  for (const auto& [level, bgr] : kLevelBgr) {
    EXPECT_GT(distance(mean_inside(shot, banner->rect), bgr), 60.0) << "the banner looks like level " << level;
  }
  EXPECT_EQ(layout.find("bar_current"), nullptr) << "a level is still shown while STALE";
  EXPECT_NE(layout.find("banner_reason")->content.find("deadline missed"), std::string::npos)
      << layout.find("banner_reason")->content;
  node->signal(SIGCONT);
  console->signal(SIGINT);
  EXPECT_EQ(console->wait_exit(), 0) << slurp(dir_ / "console.log");
}

TEST_F(ConsoleWindow, TheKeysToggleTheViewPauseItAndQuit) {
  if (!on_path("xdotool")) GTEST_SKIP() << "SKIPPED: xdotool is not installed (deploy/install-deps.sh installs it)";
  ASSERT_NO_FATAL_FAILURE(start_both(133, 1.5F, "camera"));
  auto& [node, console, shot, layout] = running_;
  // v: the shaded surface fills the view instead of the camera image.
  ASSERT_TRUE(press("v")) << slurp(dir_ / "xdotool.log");
  ASSERT_TRUE(window_shows(
      [](const cv::Mat&, const Layout& l) {
        const Box* s = l.find("surface");
        return l.find("camera") == nullptr && s != nullptr && s->rect.width > l.canvas.width / 2;
      },
      5.0, shot, layout))
      << slurp(dir_ / "out" / "window.tsv");
  // The tool in the 3D view too, inside the shaded surface's area, outlined.
  const Box* tool = layout.find("tool");
  ASSERT_NE(tool, nullptr) << "no tool in the 3D view\n" << slurp(dir_ / "out" / "window.tsv");
  const Box* surface = layout.find("surface");
  EXPECT_EQ(tool->rect & surface->rect, tool->rect) << "the tool leaves the 3D view";
  EXPECT_GT(tool->rect.area(), 100);
  cv::Mat light;
  cv::inRange(shot(tool->rect & cv::Rect({}, shot.size())), cv::Scalar(200, 200, 200), cv::Scalar(255, 255, 255), light);
  EXPECT_GT(cv::countNonZero(light), 10) << "no outline of the tool in the 3D view";
  // p: the view is paused and says so; the force panel stays live (the bar still shows the level).
  ASSERT_TRUE(press("p"));
  ASSERT_TRUE(window_shows([](const cv::Mat&, const Layout& l) { return l.find("paused") != nullptr; }, 5.0, shot, layout));
  ASSERT_NE(layout.find("bar_current"), nullptr);
  EXPECT_LT(distance(mean_inside(shot, layout.find("bar_current")->rect), kLevelBgr.at(2)), 25.0);
  // q: the console ends as on Ctrl-C, with its summary.
  ASSERT_TRUE(press("q"));
  EXPECT_EQ(console->wait_exit(10.0), 0) << slurp(dir_ / "console.log");
  EXPECT_TRUE(fs::exists(dir_ / "out" / "summary.json"));
  const std::string events = slurp(dir_ / "out" / "events.tsv");
  EXPECT_NE(events.find("key\t3D view"), std::string::npos) << events;
  EXPECT_NE(events.find("key\tview paused"), std::string::npos) << events;
}

}  // namespace
