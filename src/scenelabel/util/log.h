// Status messages for the user. Library code reports warnings and progress here; the CLI decides
// whether they are shown (-q silences information and progress, never warnings).
#pragma once

#include <string>

namespace scenelabel {

enum class LogLevel { kQuiet, kNormal };

void SetLogLevel(LogLevel level);
LogLevel GetLogLevel();

// One line to stderr: "scenelabel: message". Thread-safe.
void LogInfo(const std::string& message);
// One line to stderr: "scenelabel: warning: message". Shown even when quiet.
void LogWarning(const std::string& message);

}  // namespace scenelabel
