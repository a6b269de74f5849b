#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace teleop::server::cli {

/// Parsed `--flag value` / `--switch` arguments of one subcommand.
class Args {
 public:
  /// Parses argv-style words. `switches` are flags without a value; every other
  /// `--name` takes the next word. Throws std::invalid_argument on an unknown flag
  /// (not in `allowed` nor `switches`), a missing value or a stray word.
  Args(const std::vector<std::string>& words, const std::vector<std::string>& allowed,
       const std::vector<std::string>& switches = {});

  bool Has(const std::string& name) const;
  /// The value of `--name`, or `fallback`.
  std::string Get(const std::string& name, const std::string& fallback = "") const;
  /// The value of `--name`; throws std::invalid_argument if absent.
  std::string Require(const std::string& name) const;
  /// Every value of a repeatable `--name` (given more than once), in order; Get() is the last.
  std::vector<std::string> GetAll(const std::string& name) const;
  /// Integer value; throws std::invalid_argument if not an integer.
  int GetInt(const std::string& name, int fallback) const;
  /// Floating value; throws std::invalid_argument if not a number.
  double GetDouble(const std::string& name, double fallback) const;

 private:
  std::map<std::string, std::string> values_;
  std::map<std::string, std::vector<std::string>> all_values_;
};

}  // namespace teleop::server::cli
