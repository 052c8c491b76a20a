#pragma once
/// The fault table's text for a configuration: each fault's reason as published
/// (drive_status_t.fault_reason, the summary's faults[]) and docs/faults.md, rendered from the
/// core's templates (core::FaultTable()) with the configuration keys (config_keys.hpp) and the
/// effective values of the settings they name.

#include <cstdint>
#include <optional>
#include <string>

#include "bldc/core/drive_state_machine.hpp"
#include "bldc/core/fault.hpp"
#include "bldc/server/drive_server.hpp"

namespace bldc::server {

/// The effective settings the fault rules are set by: the values the texts show.
struct FaultSettings {
  core::DriveStateMachineConfig controller{};
  double lockstep_timeout_s = DriveServerConfig{}.lockstep_timeout_s;  ///< [s]
  /// The CAN driver's: no usable frame for this long is link_lost [ms]. Unset: the texts name
  /// the key without a value.
  std::optional<double> can_watchdog_ms;
  /// The CAN driver's: this many E2E-rejected frames in a row are e2e_failure. Unset: as above.
  std::optional<std::int64_t> can_max_e2e_failures;
};

/// The settings of a drive server's configuration (the driver's stay unset: the server does
/// not see them; no reason names them).
FaultSettings FaultSettingsOf(const DriveServerConfig& config);

/// A human-readable reason for a fault, with the value that tripped it: "no fault" for kNone,
/// "unknown fault" for a code not in the table. Publisher thread (allocates).
std::string DescribeFault(const core::Fault& fault, const FaultSettings& settings);

/// docs/faults.md for these settings: the reaction every fault shares, then the table.
std::string FaultTableMarkdown(const FaultSettings& settings);

}  // namespace bldc::server
