#pragma once
/// The LCM channel names of a drive and its emulator (README: "Watching it: LCM channels"), the
/// one place they are written. Every channel is `<NAME><suffix>`: the drive's name (lcm.name,
/// default "BLDC") followed by one of the suffixes below, so that several drives share one LCM
/// network without one hearing another's commands. The Python tools read the suffixes from this
/// file (python/CMakeLists.txt generates bldc/_channels.py from the `kSuffix...` lines).

#include <cstddef>
#include <string>
#include <string_view>

namespace bldc::server {

/// The name of a drive nobody named: its channels are those of the single-drive set-up.
inline constexpr std::string_view kDefaultDriveName = "BLDC";
/// A name is at most this long and made of A-Z, a-z, 0-9 and '_' (LCM channel names are
/// matched by regular expressions in lcm-spy and subscribers: no characters they treat specially).
inline constexpr std::size_t kMaxDriveNameLength = 32;

// The drive's channels.
inline constexpr std::string_view kSuffixSamples = "_DRIVE_SAMPLES";
inline constexpr std::string_view kSuffixState = "_DRIVE_STATE";
inline constexpr std::string_view kSuffixStatus = "_DRIVE_STATUS";
inline constexpr std::string_view kSuffixIdentified = "_IDENTIFIED_PARAMS";
inline constexpr std::string_view kSuffixLoopStats = "_LOOP_STATS";
inline constexpr std::string_view kSuffixLinkStats = "_LINK_STATS";
inline constexpr std::string_view kSuffixCommand = "_DRIVE_COMMAND";
inline constexpr std::string_view kSuffixCommandReply = "_DRIVE_COMMAND_REPLY";
inline constexpr std::string_view kSuffixWindingTemperature = "_WINDING_TEMPERATURE";
// The emulator's channels.
inline constexpr std::string_view kSuffixPlantTruth = "_PLANT_TRUTH";
inline constexpr std::string_view kSuffixPlantParams = "_PLANT_PARAMS";

/// Empty when `name` may name a drive, otherwise what is wrong with it.
inline std::string DriveNameProblem(std::string_view name) {
  if (name.empty()) return "must not be empty";
  if (name.size() > kMaxDriveNameLength) {
    return "is " + std::to_string(name.size()) + " characters long, at most " +
           std::to_string(kMaxDriveNameLength) + " are allowed";
  }
  for (const char ch : name) {
    const bool ok = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') ||
                    (ch >= '0' && ch <= '9') || ch == '_';
    if (!ok) return std::string("has '") + ch + "': use A-Z, a-z, 0-9 and '_' only";
  }
  return {};
}

/// One channel of drive `name`.
inline std::string ChannelName(std::string_view name, std::string_view suffix) {
  std::string channel(name);
  channel += suffix;
  return channel;
}

/// Every channel of one drive and its emulator, built once at start (publishing then allocates
/// nothing for the name).
struct DriveChannels {
  explicit DriveChannels(std::string_view drive_name = kDefaultDriveName)
      : name(drive_name),
        samples(ChannelName(drive_name, kSuffixSamples)),
        state(ChannelName(drive_name, kSuffixState)),
        status(ChannelName(drive_name, kSuffixStatus)),
        identified(ChannelName(drive_name, kSuffixIdentified)),
        loop_stats(ChannelName(drive_name, kSuffixLoopStats)),
        link_stats(ChannelName(drive_name, kSuffixLinkStats)),
        command(ChannelName(drive_name, kSuffixCommand)),
        command_reply(ChannelName(drive_name, kSuffixCommandReply)),
        winding_temperature(ChannelName(drive_name, kSuffixWindingTemperature)),
        plant_truth(ChannelName(drive_name, kSuffixPlantTruth)),
        plant_params(ChannelName(drive_name, kSuffixPlantParams)) {}

  std::string name;
  std::string samples;
  std::string state;
  std::string status;
  std::string identified;
  std::string loop_stats;
  std::string link_stats;
  std::string command;
  std::string command_reply;
  std::string winding_temperature;
  std::string plant_truth;
  std::string plant_params;
};

}  // namespace bldc::server
