#include "scenelabel/io/json_util.h"

#include <cmath>

#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"

namespace scenelabel {

nlohmann::json ReadJsonFile(const std::filesystem::path& path) {
  const std::string text = ReadTextFile(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path.string(), "byte " + std::to_string(e.byte),
                     "expected valid JSON, got a syntax error");
  } catch (const nlohmann::json::out_of_range&) {
    // nlohmann reports a number beyond double's range (1e400) as out_of_range 406.
    throw InputError(path.string(), "", "expected numbers a double can hold, got one out of range");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string(), "", std::string("expected valid JSON: ") + e.what());
  }
}

void WriteJsonFile(const std::filesystem::path& path, const nlohmann::json& value,
                   bool keep_backup) {
  WriteFileAtomic(path, value.dump(2) + "\n", keep_backup);
}

std::string DescribeJson(const nlohmann::json& value) {
  if (value.is_null()) return "null";
  if (value.is_boolean()) return "a boolean";
  if (value.is_number()) return "the number " + value.dump();
  if (value.is_string()) return "a string";
  if (value.is_array()) return "an array of " + std::to_string(value.size());
  return "an object";
}

const nlohmann::json& RequireField(const nlohmann::json& object, const std::string& name,
                                   const std::filesystem::path& path) {
  if (!object.is_object()) {
    throw InputError(path.string(), "", "expected a JSON object, got " + DescribeJson(object));
  }
  const auto it = object.find(name);
  if (it == object.end()) throw InputError(path.string(), "field '" + name + "'", "missing");
  return *it;
}

double RequireNumber(const nlohmann::json& value, const std::string& field,
                     const std::filesystem::path& path) {
  if (!value.is_number()) {
    throw InputError(path.string(), "field '" + field + "'",
                     "expected a number, got " + DescribeJson(value));
  }
  const double x = value.get<double>();
  if (!std::isfinite(x)) {
    throw InputError(path.string(), "field '" + field + "'", "expected a finite number");
  }
  return x;
}

int RequireInt(const nlohmann::json& value, const std::string& field,
               const std::filesystem::path& path) {
  const double x = RequireNumber(value, field, path);
  if (x != std::floor(x) || std::abs(x) > 1e9) {
    throw InputError(path.string(), "field '" + field + "'",
                     "expected an integer, got " + FormatDouble(x));
  }
  return static_cast<int>(x);
}

std::vector<double> RequireNumbers(const nlohmann::json& value, size_t count,
                                   const std::string& field, const std::filesystem::path& path) {
  if (!value.is_array() || value.size() != count) {
    throw InputError(
        path.string(), "field '" + field + "'",
        "expected an array of " + std::to_string(count) + " numbers, got " + DescribeJson(value));
  }
  std::vector<double> out;
  out.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    out.push_back(RequireNumber(value[i], field + "[" + std::to_string(i) + "]", path));
  }
  return out;
}

}  // namespace scenelabel
