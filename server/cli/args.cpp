#include "server/cli/args.h"

#include <algorithm>
#include <stdexcept>

namespace teleop::server::cli {

namespace {
bool Contains(const std::vector<std::string>& list, const std::string& word) {
  return std::find(list.begin(), list.end(), word) != list.end();
}
}  // namespace

Args::Args(const std::vector<std::string>& words, const std::vector<std::string>& allowed,
           const std::vector<std::string>& switches) {
  for (size_t i = 0; i < words.size(); ++i) {
    const std::string& word = words[i];
    if (word.rfind("--", 0) != 0) throw std::invalid_argument("unexpected argument '" + word + "'");
    std::string name = word.substr(2);
    std::string value;
    const auto eq = name.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    if (Contains(switches, name)) {
      if (inline_value) throw std::invalid_argument("--" + name + " takes no value");
      values_[name] = "1";
      continue;
    }
    if (!Contains(allowed, name)) throw std::invalid_argument("unknown option --" + name);
    if (!inline_value) {
      if (i + 1 >= words.size()) throw std::invalid_argument("--" + name + " needs a value");
      value = words[++i];
    }
    values_[name] = value;
    all_values_[name].push_back(value);
  }
}

std::vector<std::string> Args::GetAll(const std::string& name) const {
  const auto it = all_values_.find(name);
  return it == all_values_.end() ? std::vector<std::string>() : it->second;
}

bool Args::Has(const std::string& name) const { return values_.count(name) > 0; }

std::string Args::Get(const std::string& name, const std::string& fallback) const {
  const auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

std::string Args::Require(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) throw std::invalid_argument("missing required option --" + name);
  return it->second;
}

int Args::GetInt(const std::string& name, int fallback) const {
  if (!Has(name)) return fallback;
  const std::string text = Get(name);
  size_t used = 0;
  int value = 0;
  try {
    value = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty())
    throw std::invalid_argument("--" + name + " expects an integer, got '" + text + "'");
  return value;
}

double Args::GetDouble(const std::string& name, double fallback) const {
  if (!Has(name)) return fallback;
  const std::string text = Get(name);
  size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty())
    throw std::invalid_argument("--" + name + " expects a number, got '" + text + "'");
  return value;
}

}  // namespace teleop::server::cli
