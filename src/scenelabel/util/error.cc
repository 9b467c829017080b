#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {
std::string JoinMessage(const std::string& path, const std::string& where,
                        const std::string& message) {
  std::string out;
  for (const std::string* part : {&path, &where, &message}) {
    if (part->empty()) continue;
    if (!out.empty()) out += ": ";
    out += *part;
  }
  return out;
}
}  // namespace

InputError::InputError(std::string path, std::string where, std::string message)
    : std::runtime_error(JoinMessage(path, where, message)),
      path_(std::move(path)),
      where_(std::move(where)),
      message_(std::move(message)) {}

OptionError::OptionError(std::string field, std::string expected)
    : InputError(std::move(field), "", "expected " + expected), expected_(std::move(expected)) {}

namespace internal {
void ThrowCheckFailure(const char* file, int line, const char* condition,
                       const std::string& detail) {
  std::string text = std::string("internal error at ") + file + ":" + std::to_string(line) +
                     ": check failed: " + condition;
  if (!detail.empty()) text += " (" + detail + ")";
  throw InternalError(text);
}
}  // namespace internal
}  // namespace scenelabel
