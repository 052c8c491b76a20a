# The transports (bldc::transport): the AF_UNIX SOCK_SEQPACKET socket of the emulator link and
# the CAN bus seam with its SocketCAN implementation. They move frames and know nothing of what
# is in them (the frame type of a CAN bus is the wire's). Used by both ends: the drive's links
# and bldc-plant's servers.
add_library(bldc_transport
  src/unix_seqpacket.cpp
  src/lockstep_ring.cpp
  src/can_bus.cpp
  src/can_socket_bus.cpp
)
add_library(bldc::transport ALIAS bldc_transport)
target_include_directories(bldc_transport PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(bldc_transport PUBLIC bldc::wire PRIVATE bldc::rt bldc_warnings)
target_compile_features(bldc_transport PUBLIC cxx_std_20)
