# Service-manager notifications (sd_notify protocol over $NOTIFY_SOCKET, no libsystemd).
tt_add_library(service SOURCES src/notifier.cpp)

set(_tt_service_tests tests/notifier_test.cpp tests/manager_socket.cpp)
set(_tt_service_libs tissuetrack::service)
if(NOT SANITIZER)  # the allocation counter interposes malloc, as ASan/TSan do
  list(APPEND _tt_service_tests tests/notifier_alloc_test.cpp)
  list(APPEND _tt_service_libs tissuetrack::alloc_guard)
endif()
tt_add_test(service_test SOURCES ${_tt_service_tests} LIBS ${_tt_service_libs} LABELS unit)
