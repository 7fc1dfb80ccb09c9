#include <rilievo/handles.hpp>
#include <rilievo/mesh.hpp>
#include <rilievo/params.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

namespace rilievo {

HandleSets read_handles(const std::string& path, int vertex_count) {
  std::ifstream file(path);
  if (!file) throw InputError("cannot open handles file '" + path + "'");
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(file);
  } catch (const nlohmann::json::exception& error) {
    throw InputError("handles file '" + path + "' is not valid JSON: " + error.what());
  }
  const nlohmann::json& sets = document.contains("handles") ? document["handles"] : document;
  if (!sets.is_object()) throw InputError("handles file '" + path + "' holds no handle sets");

  const auto read_set = [&](const char* name) {
    std::vector<int> indices;
    if (!sets.contains(name)) return indices;
    const nlohmann::json& list = sets[name];
    if (!list.is_array()) throw InputError(std::string("handle set '") + name + "' must be a list of vertex indices");
    for (const auto& item : list) {
      if (!item.is_number_integer())
        throw InputError(std::string("handle set '") + name + "' holds a non-integer entry");
      const auto v = item.get<long long>();
      if (v < 0 || v >= vertex_count)
        throw InputError("handle " + std::to_string(v) + " in '" + name + "' does not exist (the mesh has " +
                         std::to_string(vertex_count) + " vertices)");
      indices.push_back(static_cast<int>(v));
    }
    return indices;
  };
  HandleSets handles;
  handles.back = read_set("back");
  handles.attaching = read_set("attaching");
  handles.connection = read_set("connection");
  if (!sets.contains("back") && !sets.contains("attaching") && !sets.contains("connection"))
    throw InputError("handles file '" + path + "' has none of 'back', 'attaching', 'connection'");
  const nlohmann::json* start = nullptr;
  if (&sets != &document) {
    if (document.contains("solve") && document["solve"].is_object() && document["solve"].contains("depth_fit_start"))
      start = &document["solve"]["depth_fit_start"];
  } else if (sets.contains("depth_fit_start")) {
    start = &sets["depth_fit_start"];
  }
  if (start) {
    if (!start->is_number()) throw InputError("handles file '" + path + "': 'depth_fit_start' must be a number");
    handles.depth_fit_start = start->get<double>();
  }
  return handles;
}

void validate_depth_fit_start(const HandleSets& handles) {
  if (!handles.depth_fit_start) return;
  const double start = *handles.depth_fit_start;
  if (!(std::isfinite(start) && start > 0.0 && start <= max_depth_fit_compression)) {
    char limit[32];
    std::snprintf(limit, sizeof limit, "%g", max_depth_fit_compression);
    throw InputError(std::string("the handles' depth_fit_start must be a compression in (0, ") + limit + "], not " +
                     std::to_string(start));
  }
}

}  // namespace rilievo
