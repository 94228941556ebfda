#pragma once
// proto (armbench.v1.Controller) ↔ controller registry (controllers/registry.h), for the
// translation (config/translate.h) and the server's request limits.
//
// A law's parameters are declared once, in its registry row, with a schema of their fields; the
// proto has one message per law, selected by the `Controller.params` oneof field of the row's
// name, with a field at each schema path. The translation walks the schema, and
// CheckControllerSchemas() proves the two match one to one (every row is a oneof field and back,
// every schema field is a proto field of its type, every proto leaf is a schema field): the
// tests call it, so a renamed or added proto field fails them instead of being ignored.

#include "absl/status/status.h"
#include "armbench/v1/armbench.pb.h"
#include "base/field_path.h"
#include "controllers/registry.h"

namespace armbench::config {

/// The longest expression a request may give [bytes]; longer: RESOURCE_EXHAUSTED naming the
/// field, like the server's other size limits (the proto's expression fields document it).
inline constexpr std::size_t kMaxExpressionBytes = 4096;

/// OK, or RESOURCE_EXHAUSTED "PATH: must be <= 4096 bytes (server limit), got N".
absl::Status CheckExpressionSize(const base::FieldPath& path, const std::string& text);

/// OK when the registry and the proto's Controller messages match one to one; else an error
/// naming the first mismatch ("controller.sliding_mode.phi: no such proto field").
absl::Status CheckControllerSchemas();

/// Applies every present field of `params` (the message of `row`) onto `out`; errors name the
/// field under `path` (the law's path: "controller.proposed").
absl::Status ApplyParams(const controllers::ControllerRow& row, const google::protobuf::Message& params,
                         const base::FieldPath& path, controllers::Params& out);

/// The law and every field of its parameters, as the oneof of a Controller.
v1::Controller ControllerToProto(const controllers::ControllerConfig& config);

/// Every law with each parameter's default taken from `preset`'s tuning (empty: the library
/// defaults).
v1::ListControllersResponse DescribeControllers(std::string_view preset);

}  // namespace armbench::config
