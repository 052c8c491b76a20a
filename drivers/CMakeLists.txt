# The hardware seam (bldc::drivers): the Driver interface, the emulator wire format (pure
# codec), the AF_UNIX SOCK_SEQPACKET transport and EmulatorDriver over both. Depends on the core
# (measurement types) and bldc::rt (its monotonic clock); never on the plant, the drive or LCM.
add_library(bldc_drivers
  src/driver.cpp
  src/emulator_protocol.cpp
  src/unix_seqpacket.cpp
  src/emulator_driver.cpp
)
add_library(bldc::drivers ALIAS bldc_drivers)
target_include_directories(bldc_drivers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(bldc_drivers PUBLIC bldc::core PRIVATE bldc::rt fmt::fmt bldc_warnings)
target_compile_features(bldc_drivers PUBLIC cxx_std_20)
# CAN: the bus seam (SocketCAN and an in-memory fake) and the inverter protocol (pure codec).
target_sources(bldc_drivers PRIVATE
  src/can_bus.cpp
  src/can_fake_bus.cpp
  src/can_socket_bus.cpp
  src/can_inverter_protocol.cpp
  src/can_driver.cpp
)
