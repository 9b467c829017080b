#include "scenelabel/batch/config.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace {

// "<where>.<key>": the config entry an error names.
std::string Entry(const std::string& where, const std::string& key) {
  std::string entry = where;
  entry += '.';
  entry += key;
  return entry;
}

// Options the batch sets itself: a config that sets them would fight it.
bool SetByBatch(Stage stage, const std::string& option) {
  switch (stage) {
    case Stage::kImport:
      return option == "out" || option == "o" || option == "force" || option == "keep-annotations";
    case Stage::kIntegrate:
    case Stage::kPropose:
    case Stage::kLabel:
      return false;
    case Stage::kExport:
      return option == "overwrite" || option == "scenes";
  }
  return false;
}

std::string OptionValue(const nlohmann::json& value, const std::string& source,
                        const std::string& where) {
  if (value.is_string()) return value.get<std::string>();
  if (value.is_number_integer()) return std::to_string(value.get<long long>());
  if (value.is_number()) {
    const double v = value.get<double>();
    if (!std::isfinite(v)) throw InputError(source, where, "expected a finite number");
    return FormatDouble(v);
  }
  if (value.is_array()) {
    std::string joined;
    for (const auto& item : value)
      joined += (joined.empty() ? "" : ",") + OptionValue(item, source, where);
    return joined;
  }
  throw InputError(source, where, "expected a string, number, boolean or list");
}

std::vector<std::string> OptionArgs(Stage stage, const nlohmann::json& options,
                                    const std::string& source) {
  const std::string where = std::string(StageName(stage)) + ".options";
  if (!options.is_object()) throw InputError(source, where, "expected an object of options");
  std::vector<std::string> args;
  for (const auto& [name, value] : options.items()) {
    const std::string key = name.rfind("--", 0) == 0 ? name.substr(2) : name;
    if (key.empty() || key[0] == '-')
      throw InputError(source, where,
                       "expected option names like \"voxel-size\", got '" + name + "'");
    if (SetByBatch(stage, key))
      throw InputError(source, Entry(where, key), "is set by batch itself; leave it out");
    if (value.is_boolean()) {
      if (value.get<bool>()) args.push_back("--" + key);
      continue;
    }
    args.push_back("--" + key);
    args.push_back(OptionValue(value, source, Entry(where, key)));
  }
  return args;
}

StageResources ReadResources(const nlohmann::json& section, StageResources r,
                             const std::string& source, const std::string& where) {
  if (section.contains("cpus")) {
    const auto& v = section["cpus"];
    if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 1024)
      throw InputError(source, where + ".cpus", "expected an integer in 1..1024");
    r.cpus = v.get<int>();
  }
  if (section.contains("memory")) {
    const auto& v = section["memory"];
    const auto mb = v.is_string()           ? ParseMemoryMb(v.get<std::string>())
                    : v.is_number_integer() ? std::optional<long long>(v.get<long long>())
                                            : std::nullopt;
    if (!mb || *mb < 64)
      throw InputError(source, where + ".memory", "expected e.g. \"4G\" or \"512M\"");
    r.memory_mb = *mb;
  }
  if (section.contains("time")) {
    const auto& v = section["time"];
    const auto minutes = v.is_string()           ? ParseTimeMinutes(v.get<std::string>())
                         : v.is_number_integer() ? std::optional<int>(v.get<int>())
                                                 : std::nullopt;
    if (!minutes || *minutes < 1)
      throw InputError(source, where + ".time", "expected minutes or \"H:MM:SS\"");
    r.time_minutes = *minutes;
  }
  if (section.contains("partition")) {
    if (!section["partition"].is_string())
      throw InputError(source, where + ".partition", "expected a partition name");
    r.partition = section["partition"].get<std::string>();
  }
  if (section.contains("sbatch_args")) {
    const auto& v = section["sbatch_args"];
    if (!v.is_array())
      throw InputError(source, where + ".sbatch_args", "expected a list of strings");
    for (const auto& a : v) {
      if (!a.is_string()) throw InputError(source, where + ".sbatch_args", "expected strings");
      r.sbatch_args.push_back(a.get<std::string>());
    }
  }
  return r;
}

}  // namespace

const std::vector<Stage>& SceneStages() {
  static const std::vector<Stage> stages = {Stage::kImport, Stage::kIntegrate, Stage::kPropose,
                                            Stage::kLabel};
  return stages;
}

const std::vector<Stage>& AllStages() {
  static const std::vector<Stage> stages = {Stage::kImport, Stage::kIntegrate, Stage::kPropose,
                                            Stage::kLabel, Stage::kExport};
  return stages;
}

const char* StageName(Stage stage) {
  switch (stage) {
    case Stage::kImport:
      return "import";
    case Stage::kIntegrate:
      return "integrate";
    case Stage::kPropose:
      return "propose";
    case Stage::kLabel:
      return "label";
    case Stage::kExport:
      return "export";
  }
  return "?";
}

std::optional<Stage> ParseStage(const std::string& name) {
  for (Stage s : AllStages())
    if (name == StageName(s)) return s;
  return std::nullopt;
}

BatchConfig DefaultBatchConfig() {
  BatchConfig config;
  for (Stage s : AllStages()) config.stages[s] = StageConfig();
  config.stages[Stage::kImport].resources.cpus = 1;
  config.stages[Stage::kExport].resources.cpus = 2;
  config.text = "{}";
  return config;
}

BatchConfig ParseBatchConfig(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source, "", std::string("expected JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(source, "", "expected a JSON object of stage sections");
  BatchConfig config = DefaultBatchConfig();
  config.text = text;
  StageResources defaults;
  if (j.contains("slurm")) {
    const auto& slurm = j["slurm"];
    if (!slurm.is_object()) throw InputError(source, "slurm", "expected an object");
    for (const auto& [key, value] : slurm.items()) {
      if (key != "partition" && key != "throttle" && key != "sbatch_args")
        throw InputError(source, "slurm." + key, "expected partition, throttle or sbatch_args");
    }
    if (slurm.contains("throttle")) {
      const auto& v = slurm["throttle"];
      if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() > 100000)
        throw InputError(source, "slurm.throttle", "expected an integer >= 0 (0 = no limit)");
      config.throttle = v.get<int>();
    }
    defaults = ReadResources(slurm, defaults, source, "slurm");
  }
  for (auto& [stage, sc] : config.stages) {  // the slurm section's defaults, for every stage
    sc.resources.partition = defaults.partition;
    sc.resources.sbatch_args = defaults.sbatch_args;
  }
  for (const auto& [name, section] : j.items()) {
    if (name == "slurm") continue;
    const std::optional<Stage> stage = ParseStage(name);
    if (!stage)
      throw InputError(source, name,
                       "expected a stage (import, integrate, label, export) or slurm");
    if (!section.is_object()) throw InputError(source, name, "expected an object");
    for (const auto& [key, value] : section.items()) {
      if (key != "options" && key != "cpus" && key != "memory" && key != "time" &&
          key != "partition" && key != "sbatch_args")
        throw InputError(source, Entry(name, key),
                         "expected options, cpus, memory, time, partition or sbatch_args");
    }
    StageConfig& sc = config.stages[*stage];
    sc.resources = ReadResources(section, sc.resources, source, name);
    if (section.contains("options")) sc.args = OptionArgs(*stage, section["options"], source);
  }
  return config;
}

std::string ApplyConfigOverrides(const std::string& text, const std::vector<std::string>& overrides,
                                 const std::string& option) {
  if (overrides.empty()) return text;
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) j = nlohmann::json::object();
  for (const std::string& o : overrides) {
    const size_t eq = o.find('=');
    const std::vector<std::string> path =
        SplitFields(o.substr(0, eq == std::string::npos ? 0 : eq), '.');
    if (eq == std::string::npos || path.size() < 2 || path.size() > 3)
      throw InputError(
          option, "",
          "expected <stage>.<key>=<value> or <stage>.options.<flag>=<value>, got '" + o + "'");
    nlohmann::json value = nlohmann::json::parse(o.substr(eq + 1), nullptr, false);
    if (value.is_discarded()) value = o.substr(eq + 1);
    nlohmann::json* at = &j;
    for (size_t k = 0; k + 1 < path.size(); ++k) {
      if (!at->contains(path[k]) || !(*at)[path[k]].is_object())
        (*at)[path[k]] = nlohmann::json::object();
      at = &(*at)[path[k]];
    }
    (*at)[path.back()] = value;
  }
  return j.dump(2);
}

BatchConfig ReadBatchConfig(const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path))
    throw InputError(path.string(), "", "file not found");
  return ParseBatchConfig(ReadTextFile(path), path.string());
}

std::optional<long long> ParseMemoryMb(const std::string& text) {
  if (text.empty()) return std::nullopt;
  long long scale = 1;
  std::string number = text;
  const char unit = static_cast<char>(std::toupper(static_cast<unsigned char>(text.back())));
  if (unit == 'G' || unit == 'M' || unit == 'T') {
    scale = unit == 'G' ? 1024 : unit == 'T' ? 1024 * 1024 : 1;
    number = text.substr(0, text.size() - 1);
  }
  const auto v = ParseInt(number);
  if (!v || *v <= 0 || *v > (1LL << 40) / scale) return std::nullopt;
  return *v * scale;
}

std::optional<int> ParseTimeMinutes(const std::string& text) {
  long long days = 0;
  std::string rest = text;
  const size_t dash = text.find('-');
  if (dash != std::string::npos) {
    const auto d = ParseInt(text.substr(0, dash));
    if (!d || *d < 0) return std::nullopt;
    days = *d;
    rest = text.substr(dash + 1);
  }
  const std::vector<std::string> parts = SplitFields(rest, ':');
  std::vector<long long> values;
  for (const std::string& p : parts) {
    const auto v = ParseInt(p);
    if (!v || *v < 0) return std::nullopt;
    values.push_back(*v);
  }
  long long seconds = 0;
  if (values.size() == 1 && dash == std::string::npos)
    seconds = values[0] * 60;  // minutes
  else if (values.size() == 1)
    seconds = values[0] * 3600;  // d-h
  else if (values.size() == 2 && dash != std::string::npos)
    seconds = values[0] * 3600 + values[1] * 60;  // d-h:m
  else if (values.size() == 2)
    seconds = values[0] * 60 + values[1];  // m:s
  else if (values.size() == 3)
    seconds = values[0] * 3600 + values[1] * 60 + values[2];
  else
    return std::nullopt;
  const long long minutes = days * 1440 + (seconds + 59) / 60;
  if (minutes > 10LL * 365 * 1440) return std::nullopt;
  return static_cast<int>(minutes);
}

}  // namespace scenelabel
