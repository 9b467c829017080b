// Error types of scenelabel. Library code throws; only the CLI main, the studio's action runner and
// the pipeline stage runner catch.
#pragma once

#include <stdexcept>
#include <string>

namespace scenelabel {

// Bad input: a missing or malformed file, an option out of range. what() is one line:
// "<path>: <where>: <message>" (parts that are empty are left out), where `where` names the line,
// field or frame and `message` says "expected X, got Y".
class InputError : public std::runtime_error {
 public:
  InputError(std::string path, std::string where, std::string message);

  const std::string& path() const { return path_; }
  const std::string& where() const { return where_; }
  const std::string& message() const { return message_; }

 private:
  std::string path_;
  std::string where_;
  std::string message_;
};

// An option out of range, named by its field in the core's options struct ("voxel_size",
// "tsdf.voxel_size" for a nested one). Options::Validate() throws it; the CLI renames the field to
// its command-line flag (cli::ValidateOptions). what() is "<field>: expected ...".
class OptionError : public InputError {
 public:
  OptionError(std::string field, std::string expected);

  const std::string& field() const { return path(); }
  const std::string& expected() const { return expected_; }  // without the word "expected"

 private:
  std::string expected_;
};

// Runs `validate` (a nested options struct's Validate) and prefixes the field an OptionError
// names with `prefix` and a dot.
template <class Validate>
void ValidateNested(const std::string& prefix, Validate&& validate) {
  try {
    validate();
  } catch (const OptionError& e) {
    throw OptionError(prefix + "." + e.field(), e.expected());
  }
}

// An internal invariant that does not hold: a bug in scenelabel, never the user's input.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

namespace internal {
[[noreturn]] void ThrowCheckFailure(const char* file, int line, const char* condition,
                                    const std::string& detail);
}  // namespace internal

}  // namespace scenelabel

// SL_CHECK(cond) and SL_CHECK_MSG(cond, "detail") throw InternalError with file:line.
#define SL_CHECK(cond)                                                                     \
  do {                                                                                     \
    if (!(cond)) ::scenelabel::internal::ThrowCheckFailure(__FILE__, __LINE__, #cond, ""); \
  } while (0)
#define SL_CHECK_MSG(cond, detail)                                                             \
  do {                                                                                         \
    if (!(cond)) ::scenelabel::internal::ThrowCheckFailure(__FILE__, __LINE__, #cond, detail); \
  } while (0)
