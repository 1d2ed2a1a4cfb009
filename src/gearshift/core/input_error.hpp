// Errors in user input (files, CLI arguments, specs). Thrown only on the
// non-real-time side while loading and validating; the CLI turns one into a
// single line "gearshift: <where>: <what>" and exit status 2.
#pragma once

#include <stdexcept>
#include <string>

namespace gearshift {

class InputError : public std::runtime_error {
 public:
  // where: the file (with line or key path) or the CLI option at fault.
  // what: what was wrong and what was expected.
  InputError(std::string where, const std::string& what)
      : std::runtime_error(where.empty() ? what : where + ": " + what), where_(std::move(where)) {}

  const std::string& where() const noexcept { return where_; }

 private:
  std::string where_;
};

}  // namespace gearshift
