# bldc-plant, the emulator process. The server logic (options, the one lockstep / real-time
# loop with its two transports, the LCM truth publisher) is a library so tests can drive it.
# Sits above the plant, the wire contracts, the transports and rt (never the drive's links,
# bldc::drivers); nothing depends on it.
add_library(bldc_plant_app STATIC
  plant_app_options.cpp
  power_stage.cpp
  plant_loop.cpp
  emulator_server.cpp
  can_inverter_server.cpp
  truth_publisher.cpp
)
add_library(bldc::plant_app ALIAS bldc_plant_app)
target_include_directories(bldc_plant_app PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_link_libraries(bldc_plant_app
  PUBLIC bldc::plant bldc::wire bldc::inv bldc::transport bldc::rt bldc::config
  PRIVATE bldc::lcm_runtime CLI11::CLI11 fmt::fmt bldc_warnings)

add_executable(bldc-plant bldc_plant_main.cpp)
target_link_libraries(bldc-plant PRIVATE bldc::plant_app fmt::fmt bldc_warnings)
