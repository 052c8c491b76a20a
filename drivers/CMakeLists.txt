# The drive's side of the hardware seam (bldc::drivers): the Driver interface and its two links,
# EmulatorDriver (emulator frames over the seqpacket socket) and CanDriver (inverter frames over
# a CanBus), with the bookkeeping they share. The wire contracts and the transports are targets
# of their own below, which the plant uses too. Depends on the core (measurement types) and
# bldc::rt (its monotonic clock); never on the plant, the drive server or LCM.
add_subdirectory(wire)       # bldc::wire: mode code, status bits, emulator and CAN codecs
add_subdirectory(transport)  # bldc::transport: seqpacket socket, CAN bus seam, SocketCAN

add_library(bldc_drivers
  src/driver.cpp
  src/emulator_driver.cpp
  src/can_driver.cpp
)
add_library(bldc::drivers ALIAS bldc_drivers)
target_include_directories(bldc_drivers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(bldc_drivers
  PUBLIC bldc::core bldc::wire bldc::transport
  PRIVATE bldc::rt fmt::fmt bldc_warnings)
target_compile_features(bldc_drivers PUBLIC cxx_std_20)
