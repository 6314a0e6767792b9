#include "tools/replay/offline_replay.h"

#include <limits>

#include "tools/record/recording_convert.h"
#include "learner/weights_hash.h"

namespace rqf {

StatusOr<OfflineReplayResult> ReplayOffline(RecordingReader* reader, LearnerEngine* engine) {
  OfflineReplayResult result;
  // In lockstep mode the updates run inside Ingest, so they are counted from the engine's totals.
  const int64_t updates_before = engine->Stats().updates;
  recording::Record record;
  while (true) {
    RQF_ASSIGN_OR_RETURN(const bool more, reader->Next(&record));
    if (!more) break;
    ++result.records;
    const std::string where = "record " + std::to_string(result.records) + " before byte " +
                              std::to_string(reader->offset()) + " of " + reader->path().string();
    switch (record.payload_case()) {
      case recording::Record::kTransitions: {
        StatusOr<TransitionBatch> batch = FromRecording(record.transitions());
        if (!batch.ok()) return batch.status().Annotate(where);
        ++result.batches;
        if (const std::optional<RejectReason> reason = engine->Ingest(*batch)) {
          ++result.batches_rejected;
          ++result.rejected_by_reason[RejectReasonName(*reason)];
        }
        engine->RunPendingUpdates(std::numeric_limits<int64_t>::max());
        if (engine->MaybeWeights()) ++result.weights_taken;
        break;
      }
      case recording::Record::kEpisode: {
        StatusOr<EpisodeReport> report = FromRecording(record.episode());
        if (!report.ok()) return report.status().Annotate(where);
        ++result.episodes;
        if (!engine->OnEpisode(*report)) ++result.episodes_rejected;
        break;
      }
      case recording::Record::kControl:
        ++result.controls_skipped;
        break;
      case recording::Record::kCommand: {
        StatusOr<OperatorCommand> command = FromRecording(record.command());
        if (!command.ok()) return command.status().Annotate(where);
        ++result.commands;
        if (engine->ApplyCommand(*command).result() == kReplyApplied) ++result.commands_applied;
        break;
      }
      case recording::Record::PAYLOAD_NOT_SET:
        return InternalError(where + ": the reader returned a record without payload");
    }
  }
  result.updates = engine->Stats().updates - updates_before;
  result.closed_cleanly = reader->closed_cleanly();
  result.truncated_tail = reader->truncated_tail();
  result.weights_hash = WeightsHash(engine->CurrentWeights());
  return result;
}

}  // namespace rqf
