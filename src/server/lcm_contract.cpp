// The LCM wire values of the drive's int-coded fields are the constants declared in
// lcm_types/*.lcm; the C++ enums behind them are defined in the core and the drivers. This file
// ties each pair at compile time (the drive state to the power-stage wire code is tied in
// bldc/wire/power_stage_codes.hpp), so neither side can be renumbered alone. It has no code.

#include <type_traits>

#include "bldc/core/drive_state.hpp"
#include "bldc/core/drive_state_machine.hpp"
#include "bldc/core/fault.hpp"
#include "bldc/transport/can_bus.hpp"
#include "bldc_lcm/drive_command_t.hpp"
#include "bldc_lcm/drive_samples_t.hpp"
#include "bldc_lcm/drive_state_t.hpp"
#include "bldc_lcm/drive_status_t.hpp"
#include "bldc_lcm/identified_params_t.hpp"
#include "bldc_lcm/link_stats_t.hpp"

namespace bldc::server {
namespace {

template <typename Enum>
constexpr auto Wire(Enum e) noexcept {
  return static_cast<std::underlying_type_t<Enum>>(e);
}

// core::DriveState <-> the MODE_* of every message that carries the drive's state.
template <typename Message>
constexpr bool ModesMatch() noexcept {
  using S = core::DriveState;
  return Message::MODE_IDLE == Wire(S::kIdle) && Message::MODE_IDENTIFY == Wire(S::kIdentify) &&
         Message::MODE_CONTROL == Wire(S::kControl) && Message::MODE_FAULT == Wire(S::kFault);
}
static_assert(ModesMatch<bldc_lcm::drive_samples_t>());
static_assert(ModesMatch<bldc_lcm::drive_state_t>());
static_assert(ModesMatch<bldc_lcm::drive_status_t>());

// core::Estimator <-> ESTIMATOR_*.
static_assert(bldc_lcm::identified_params_t::ESTIMATOR_ALGEBRAIC ==
              Wire(core::Estimator::kAlgebraic));
static_assert(bldc_lcm::identified_params_t::ESTIMATOR_OUTPUT_ERROR ==
              Wire(core::Estimator::kOutputError));

// core::PlausibilityStatus <-> REFINE_* (REFINE_NONE: no fit arrived with this message).
constexpr bool RefineStatusesMatch() noexcept {
  using P = core::PlausibilityStatus;
  using M = bldc_lcm::identified_params_t;
  return M::REFINE_OK == Wire(P::kOk) && M::REFINE_NOT_CONDITIONED == Wire(P::kNotConditioned) &&
         M::REFINE_NOT_FINITE == Wire(P::kNotFinite) &&
         M::REFINE_NON_POSITIVE == Wire(P::kNonPositive) &&
         M::REFINE_OUT_OF_BOUNDS == Wire(P::kOutOfBounds) &&
         M::REFINE_TOO_UNCERTAIN == Wire(P::kTooUncertain) && M::REFINE_NONE < 0;
}
static_assert(RefineStatusesMatch());

// core::FaultCode::kNone <-> FAULT_NONE (the other codes are the fault table's, published with
// their names).
static_assert(bldc_lcm::drive_state_t::FAULT_NONE == Wire(core::FaultCode::kNone));
static_assert(bldc_lcm::drive_status_t::FAULT_NONE == Wire(core::FaultCode::kNone));

// core::CommandType <-> drive_command_t's commands (ARM, DISARM: the command gate's alone).
using Command = bldc_lcm::drive_command_t;
using core::CommandType;
static_assert(Command::START_IDENTIFICATION == Wire(CommandType::kStartIdentification));
static_assert(Command::START_CONTROL == Wire(CommandType::kStartControl));
static_assert(Command::SET_REFERENCE == Wire(CommandType::kSetReference));
static_assert(Command::STOP == Wire(CommandType::kStop));
static_assert(Command::CLEAR_FAULT == Wire(CommandType::kClearFault));

// transport::CanBusState <-> link_stats_t.bus_state.
using Link = bldc_lcm::link_stats_t;
using transport::CanBusState;
static_assert(Link::BUS_ERROR_ACTIVE == Wire(CanBusState::kErrorActive));
static_assert(Link::BUS_ERROR_WARNING == Wire(CanBusState::kErrorWarning));
static_assert(Link::BUS_ERROR_PASSIVE == Wire(CanBusState::kErrorPassive));
static_assert(Link::BUS_OFF == Wire(CanBusState::kBusOff));

}  // namespace
}  // namespace bldc::server
