#include "client/point_request.h"

namespace armbench::client {

PointRequestFn PointRequestWithSets() {
  return [](const v1::SimulateRequest& base,
            const std::vector<std::string>& sets) -> absl::StatusOr<v1::SimulateRequest> {
    v1::SimulateRequest request = base;
    for (const std::string& set : sets) request.add_set(set);
    return request;
  };
}

}  // namespace armbench::client
