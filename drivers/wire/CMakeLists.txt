# The wire contracts (bldc::wire): what the drive and a power stage say to each other — the
# drive's mode code and the power stage's status bits, the emulator's frames and the CAN
# inverter's frames with their E2E check. Pure codecs: no I/O, no allocation, no exceptions.
# Depends on the core's measurement types and the inverter library's protocol constants; the drive side (bldc::drivers) and the plant
# side (bldc::plant_app) both depend on it, so neither includes the other.
add_library(bldc_wire
  src/emulator_protocol.cpp
  src/can_inverter_protocol.cpp
)
add_library(bldc::wire ALIAS bldc_wire)
target_include_directories(bldc_wire PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(bldc_wire PUBLIC bldc::core bldc::inv PRIVATE bldc_warnings)
target_compile_features(bldc_wire PUBLIC cxx_std_20)
