// Plug-in registry helpers (the registry itself is generated: plugins_generated.cpp.in).
#include "uwbsim/plugins.h"

namespace uwbsim {

std::string plugin_names(const std::string& kind) {
  const PluginRegistry& r = plugins();
  std::string out;
  auto add = [&out](const std::string& name) { out += (out.empty() ? "" : "|") + name; };
  if (kind == "agents")
    for (const auto& [k, v] : r.vehicles) add(k);
  if (kind == "controllers")
    for (const auto& [k, v] : r.controllers) add(k);
  if (kind == "beacons")
    for (const auto& [k, v] : r.schemes) add(k);
  if (kind == "estimators")
    for (const auto& [k, v] : r.estimators) add(k);
  return out;
}

}  // namespace uwbsim
