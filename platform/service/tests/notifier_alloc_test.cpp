// The notifications are sent from real-time tasks (the health task feeds the watchdog): once the
// notifier is built, sending allocates nothing.
#include <gtest/gtest.h>

#include "manager_socket.hpp"
#include "tissuetrack/rt/testing/allocation_counter.hpp"
#include "tissuetrack/service/notifier.hpp"

namespace tt::service {
namespace {

TEST(NotifierAllocation, NotificationsAllocateNothing) {
  ASSERT_TRUE(rt::testing::interposer_active());
  testing::ManagerSocket manager;
  Notifier n(manager.address());
  int sent = 0;
  {
    rt::testing::AllocationCounter guard;
    sent += n.ready();
    sent += n.watchdog();
    sent += n.status("running");
    sent += n.stopping();
    guard.stop();
    EXPECT_EQ(guard.allocations(), 0u);
  }
  EXPECT_EQ(sent, 4);
  EXPECT_EQ(manager.receive(), "READY=1") << "the counted calls really sent";
}

}  // namespace
}  // namespace tt::service
