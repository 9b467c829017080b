// Reading JSON files with errors that name the file and the field.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace scenelabel {

// Parses a JSON file; InputError "<path>: expected JSON, got ..." on a syntax error.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);

// Writes `value` (indented by 2) atomically, optionally keeping the previous version as .bak.
void WriteJsonFile(const std::filesystem::path& path, const nlohmann::json& value,
                   bool keep_backup = false);

// Field accessors that throw InputError(path, "field 'name'", "expected ..., got ...").
const nlohmann::json& RequireField(const nlohmann::json& object, const std::string& name,
                                   const std::filesystem::path& path);
double RequireNumber(const nlohmann::json& value, const std::string& field,
                     const std::filesystem::path& path);
int RequireInt(const nlohmann::json& value, const std::string& field,
               const std::filesystem::path& path);
// An array of exactly `count` finite numbers.
std::vector<double> RequireNumbers(const nlohmann::json& value, size_t count,
                                   const std::string& field, const std::filesystem::path& path);

// A short description of a JSON value's type for error messages ("a string", "an array of 4").
std::string DescribeJson(const nlohmann::json& value);

}  // namespace scenelabel
