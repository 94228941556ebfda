#pragma once
// The bundled arm models: URDF files of models/ compiled into the library (the server reads no
// paths), named by ArmSpec::model.

#include <span>
#include <string>
#include <string_view>

namespace armbench::scenes {

struct BundledModel {
  std::string_view name;         ///< "panda"
  std::string_view description;  ///< one line, with the source of its parameters
  std::string_view urdf;         ///< the file's text
};

/// Every bundled model, in catalogue order.
std::span<const BundledModel> BundledModels();
/// The model named `name`, or null.
const BundledModel* FindBundledModel(std::string_view name);
/// "panda, ur5" (for error messages).
std::string BundledModelNames();

}  // namespace armbench::scenes
