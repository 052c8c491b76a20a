#pragma once
/// The drive's LCM channel names (README: "Watching it: LCM channels").

namespace bldc::server {

inline constexpr const char* kChannelSamples = "BLDC_DRIVE_SAMPLES";
inline constexpr const char* kChannelState = "BLDC_DRIVE_STATE";
inline constexpr const char* kChannelStatus = "BLDC_DRIVE_STATUS";
inline constexpr const char* kChannelIdentified = "BLDC_IDENTIFIED_PARAMS";
inline constexpr const char* kChannelLoopStats = "BLDC_LOOP_STATS";
inline constexpr const char* kChannelLinkStats = "BLDC_LINK_STATS";
inline constexpr const char* kChannelCommand = "BLDC_DRIVE_COMMAND";
inline constexpr const char* kChannelCommandReply = "BLDC_DRIVE_COMMAND_REPLY";

}  // namespace bldc::server
