#include "server/run_builder.h"

#include <chrono>
#include <future>
#include <utility>

#include "absl/strings/str_format.h"
#include "server/chunk_sink.h"
#include "server/run_header.h"
#include "store/provenance.h"

namespace armbench::server {
namespace {

// The registry name of the scenario's controller: the name of its oneof's field.
std::string ControllerName(const v1::Controller& controller) {
  const auto* oneof = controller.GetDescriptor()->FindOneofByName("params");
  const auto* field = controller.GetReflection()->GetOneofFieldDescriptor(controller, oneof);
  return field == nullptr ? "" : field->name();
}

}  // namespace

std::string RunBuilder::NewRunId() { return absl::StrFormat("r%06d", next_run_++); }

absl::StatusOr<Job> RunBuilder::BuildJob(PlannedRun planned, std::string run_id,
                                         const std::function<bool()>& cancelled) {
  auto sim = planned.controller
                 ? sim::Simulation::Create(planned.run.scenario, std::move(planned.controller),
                                           cancelled)
                 : sim::Simulation::Create(planned.run.scenario, planned.controller_path,
                                           cancelled);
  if (!sim.ok()) return sim.status();
  return JobOf(std::move(planned), *std::move(sim), std::move(run_id));
}

Job RunBuilder::JobOf(PlannedRun planned, std::unique_ptr<sim::Simulation> sim,
                      std::string run_id) {
  Job job;
  job.run_id = run_id.empty() ? NewRunId() : std::move(run_id);
  job.label = std::move(planned.label);
  job.sim = std::move(sim);
  job.chunk_samples =
      ChunkSamplesFor(job.sim->signals(), planned.run.chunk_samples, options_.max_chunk_bytes);
  job.header = BuildRunHeader(job.run_id, *job.sim, job.chunk_samples);
  *job.header.mutable_provenance() =
      store::RunProvenanceOf(job.header.scenario(), absl::Now(), planned.context);
  if (recorder_ != nullptr) job.header.set_stored_run_id(recorder_->StoredRunId(job.run_id));
  job.context = std::move(planned.context);
  return job;
}

void RunBuilder::StoreEnded(const v1::RunHeader& header, const std::string& label,
                            const v1::RunContext& context, const v1::RunSummary& summary,
                            std::vector<v1::SampleChunk> chunks) {
  if (recorder_ == nullptr || header.stored_run_id().empty()) return;
  v1::GetRunResponse run;
  v1::StoredRunEntry& entry = *run.mutable_entry();
  entry.set_run_id(header.stored_run_id());
  entry.set_server_run_id(header.run_id());
  entry.set_start_time(header.provenance().start_time());
  entry.set_end_time(store::IsoTimeUtc(absl::Now()));
  entry.set_preset(header.scenario().preset());
  entry.set_controller(ControllerName(header.scenario().controller()));
  entry.set_label(label.empty() ? entry.controller() : label);
  entry.set_reason(summary.reason());
  *entry.mutable_tags() = context.tags();
  entry.set_group(context.group());
  *entry.mutable_metrics() = summary.metrics();
  *entry.mutable_provenance() = header.provenance();
  *run.mutable_header() = header;
  *run.mutable_summary() = summary;
  for (v1::SampleChunk& chunk : chunks) *run.add_chunks() = std::move(chunk);
  const std::shared_future<absl::Status> stored = recorder_->Record(std::move(run));
  if (stored.wait_for(std::chrono::seconds(0)) == std::future_status::ready) return;
  const bool parked = pool_.Park();
  stored.wait();  // the store's commit, not a timer
  if (parked) pool_.Unpark();
}

}  // namespace armbench::server
