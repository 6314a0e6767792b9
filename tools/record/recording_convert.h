// Conversions between the DDS wire types (idl/*.idl: rqf::TransitionBatch, rqf::EpisodeReport,
// rqf::Control, rqf::OperatorCommand) and their recording messages (idl/recording.proto), field for field and bit-exact: floats
// keep their bits (NaN payloads included) and enumerations keep their integer values, also values the
// learner would reject, so that a replayed sample equals the received one (operator==) and meets the
// learner's rejection rules exactly as the original did.
#pragma once

#include "common/status.h"
#include "idl/command.h"
#include "idl/control.h"
#include "idl/episode_report.h"
#include "idl/recording.pb.h"
#include "idl/transition_batch.h"

namespace rqf {

recording::TransitionBatch ToRecording(const TransitionBatch& batch);
recording::EpisodeReport ToRecording(const EpisodeReport& report);
recording::ControlState ToRecording(const Control& control);
recording::OperatorCommand ToRecording(const OperatorCommand& command);

// The wire sample of a recorded one. kDataLoss if an enumeration value does not fit the wire type's octet
// (only a file not written by ToRecording can hold one).
StatusOr<TransitionBatch> FromRecording(const recording::TransitionBatch& batch);
StatusOr<EpisodeReport> FromRecording(const recording::EpisodeReport& report);
StatusOr<Control> FromRecording(const recording::ControlState& control);
StatusOr<OperatorCommand> FromRecording(const recording::OperatorCommand& command);

}  // namespace rqf
