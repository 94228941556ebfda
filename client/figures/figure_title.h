#pragma once
// What the figures of a run or a comparison say was run: the preset and every field of the runs
// that differs from it, in --set's syntax (PATH=VALUE), found by reflection over the request
// protos; a controller parameter some runs of a kind have and others not goes into their legend
// entries.

#include <string>
#include <vector>

#include "armbench/v1/armbench.pb.h"
#include "client/runner.h"

namespace armbench::client {

struct FigureCaption {
  /// "paper-mimo2, faults.polarity=negative, controller.proposed.k=50", or "standalone
  /// scenario FILE (no preset)" without one (wrapped at its commas by the figures).
  std::string title;
  /// Per run: its own controller parameters that neither the title nor its label says ("k=50"),
  /// for its legend entry; empty when there are none.
  std::vector<std::string> label_notes;
};

/// Every field `message` sets (that differs from its type's defaults), as PATH=VALUE in --set's
/// syntax ("options.duration=5", "faults.polarity=negative"), in field order; the top-level
/// fields named in `skip` left out.
std::vector<std::string> FieldsSet(const google::protobuf::Message& message,
                                   const std::vector<std::string>& skip);

/// The caption of the figures of `runs`, started from `preset` (null: a standalone scenario),
/// `scenario_file` the --scenario given (empty: none).
FigureCaption CaptionFigures(const v1::Preset* preset, const std::string& scenario_file,
                             const std::vector<RunRecord>& runs);

}  // namespace armbench::client
