#pragma once
/// The fault table's prose: each fault's reason as published (drive_status_t.fault_reason, the
/// summary's faults[]) and docs/faults.md, both from the core's table (core::FaultTable()).

#include <string>

#include "bldc/core/drive_controller.hpp"
#include "bldc/core/fault.hpp"

namespace bldc::drive {

/// A human-readable reason for a fault, with the value that tripped it.
std::string DescribeFault(const core::Fault& fault, const core::DriveControllerConfig& config);

/// docs/faults.md: the fault table of the core, with the reaction every fault shares.
std::string FaultTableMarkdown();

}  // namespace bldc::drive
