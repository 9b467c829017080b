// Locale-independent text parsing helpers for the CSV/TXT formats we read.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace scenelabel {

// Removes leading and trailing spaces, tabs, CR and LF.
std::string_view Trim(std::string_view text);

// Splits on `separator` and trims each field ("1.0, 2.0" -> {"1.0", "2.0"}).
std::vector<std::string> SplitFields(std::string_view line, char separator);

// Splits on runs of spaces, tabs and line breaks.
std::vector<std::string> SplitWhitespace(std::string_view line);

// Parses a whole field as a number in the classic locale; nullopt when the field is not exactly
// one number. NaN and infinity parse (callers decide whether they are allowed).
std::optional<double> ParseDouble(std::string_view field);
std::optional<long long> ParseInt(std::string_view field);

// Formats a double with the shortest text that reads back to the same value.
std::string FormatDouble(double value);

// Frame stems: 12 -> "000012".
std::string FrameStem(int frame);

// Reads a whole text file; throws InputError naming the file when it cannot be read.
std::string ReadTextFile(const std::filesystem::path& path);

// Splits text into lines (LF or CRLF), keeping empty lines so line numbers stay true.
std::vector<std::string> SplitLines(const std::string& text);

}  // namespace scenelabel
