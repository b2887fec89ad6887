// The notifier speaks systemd's notify protocol: each call is one datagram with one assignment,
// to the socket that NOTIFY_SOCKET names (a path or an abstract name), and nothing without one.
#include <gtest/gtest.h>

#include <stdlib.h>
#include <unistd.h>

#include <stdexcept>
#include <string>

#include "manager_socket.hpp"
#include "tissuetrack/service/notifier.hpp"

namespace tt::service {
namespace {

using testing::ManagerSocket;

// Sets an environment variable for one test and restores the previous value after it.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    if (value) ::setenv(name, value, 1); else ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (had_) ::setenv(name_, old_.c_str(), 1); else ::unsetenv(name_);
  }

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

TEST(Notifier, SendsReadyWatchdogStoppingAndStatusToNotifySocket) {
  ManagerSocket manager;
  ScopedEnv env("NOTIFY_SOCKET", manager.address().c_str());
  Notifier n = Notifier::from_environment();
  ASSERT_TRUE(n.enabled());

  EXPECT_TRUE(n.ready());
  EXPECT_EQ(manager.receive(), "READY=1");
  EXPECT_TRUE(n.watchdog());
  EXPECT_EQ(manager.receive(), "WATCHDOG=1");
  EXPECT_TRUE(n.status("running, 30 fps"));
  EXPECT_EQ(manager.receive(), "STATUS=running, 30 fps");
  EXPECT_TRUE(n.stopping());
  EXPECT_EQ(manager.receive(), "STOPPING=1");
  EXPECT_EQ(manager.receive(50), std::nullopt) << "one datagram per call";
}

TEST(Notifier, ReachesAnAbstractSocket) {
  ManagerSocket manager(/*abstract=*/true);
  ASSERT_EQ(manager.address().front(), '@');
  Notifier n(manager.address());
  EXPECT_TRUE(n.ready());
  EXPECT_EQ(manager.receive(), "READY=1");
}

TEST(Notifier, StatusIsOneLineAndBounded) {
  ManagerSocket manager;
  Notifier n(manager.address());
  EXPECT_TRUE(n.status("two\nlines"));
  EXPECT_EQ(manager.receive(), "STATUS=two lines") << "a newline would start a second assignment";
  EXPECT_TRUE(n.status(std::string(1000, 'x')));
  EXPECT_EQ(manager.receive(), "STATUS=" + std::string(Notifier::kMaxStatus, 'x'));
}

TEST(Notifier, WithoutNotifySocketIsDisabledAndSendsNothing) {
  ScopedEnv env("NOTIFY_SOCKET", nullptr);
  Notifier n = Notifier::from_environment();
  EXPECT_FALSE(n.enabled());
  EXPECT_FALSE(n.ready());
  EXPECT_FALSE(n.watchdog());
  EXPECT_FALSE(n.status("x"));
}

TEST(Notifier, AManagerThatWentAwayIsReportedNotWaitedFor) {
  std::string address;
  Notifier n;
  {
    ManagerSocket manager;
    address = manager.address();
    n = Notifier(address);
    ASSERT_TRUE(n.ready());
  }
  EXPECT_FALSE(n.watchdog()) << "the socket file is gone: the send fails at once";
}

TEST(Notifier, RefusesAnAddressThatIsNeitherAPathNorAbstract) {
  try {
    Notifier n("run/notify");
    FAIL() << "a relative address was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("run/notify"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Notifier(std::string(200, '/')), std::runtime_error) << "longer than sun_path";
}

TEST(WatchdogInterval, ReadsWatchdogUsecForThisProcessOnly) {
  const std::string self = std::to_string(::getpid());
  {
    ScopedEnv usec("WATCHDOG_USEC", "2000000");
    ScopedEnv pid("WATCHDOG_PID", self.c_str());
    EXPECT_EQ(watchdog_interval_from_environment(), std::chrono::seconds(2));
  }
  {
    ScopedEnv usec("WATCHDOG_USEC", "2000000");
    ScopedEnv pid("WATCHDOG_PID", nullptr);
    EXPECT_EQ(watchdog_interval_from_environment(), std::chrono::seconds(2)) << "no PID: meant for us";
  }
  {
    ScopedEnv usec("WATCHDOG_USEC", "2000000");
    ScopedEnv pid("WATCHDOG_PID", "1");
    EXPECT_EQ(watchdog_interval_from_environment(), std::chrono::microseconds(0)) << "meant for another process";
  }
  {
    ScopedEnv usec("WATCHDOG_USEC", "soon");
    ScopedEnv pid("WATCHDOG_PID", nullptr);
    EXPECT_EQ(watchdog_interval_from_environment(), std::chrono::microseconds(0));
  }
  {
    ScopedEnv usec("WATCHDOG_USEC", nullptr);
    EXPECT_EQ(watchdog_interval_from_environment(), std::chrono::microseconds(0));
  }
}

}  // namespace
}  // namespace tt::service
