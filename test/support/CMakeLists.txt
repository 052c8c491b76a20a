# Test doubles shared by several suites, never linked into a program. (alloc_counter.cpp and
# child_process.cpp are compiled into the tests that use them: the allocation counter replaces
# the global operator new, which no other test may get by linking a library.)
# FakeCanBus / FakeCanLink: two in-memory CAN endpoints wired to each other, with fault plans.
add_library(bldc_test_fake_can_bus STATIC fake_can_bus.cpp)
add_library(bldc::test_fake_can_bus ALIAS bldc_test_fake_can_bus)
target_link_libraries(bldc_test_fake_can_bus PUBLIC bldc::transport PRIVATE bldc_warnings)
