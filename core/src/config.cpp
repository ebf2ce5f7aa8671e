// core/config.cpp — ConfigBinder: read, validate, print and document one TOML configuration.
#include "core/config.h"

#include <cmath>
#include <set>
#include <sstream>

namespace periscope::core {

struct ConfigBinder::State {
  toml::table output;
  std::vector<std::string> errors;
  std::set<std::string, std::less<>> bound;  // dotted paths of bound keys and sections
  struct DocSection {
    std::string path;
    std::string doc;
    std::string text;
  };
  std::vector<DocSection> docs{DocSection{}};
};

namespace {

std::string show(const toml::node& n) {
  std::ostringstream s;
  n.visit([&](const auto& v) { s << v; });
  return s.str();
}

std::string joinAllowed(const std::vector<std::string_view>& allowed) {
  std::string out;
  for (std::size_t i = 0; i < allowed.size(); ++i) {
    if (i > 0) out += ", ";
    // Appended piecewise: `"\"" + std::string(...)` draws a false -Wrestrict from GCC 12 at -O3
    // (GCC bug 105329).
    out += '"';
    out += allowed[i];
    out += '"';
  }
  return out;
}

template <class T>
std::string rangeText(Range<T> r) {
  std::ostringstream s;
  s << "[" << r.min << ", " << r.max << "]";
  return s.str();
}

}  // namespace

ConfigBinder::ConfigBinder(const toml::table* input)
    : state_(std::make_shared<State>()), input_(input), output_(nullptr), doc_section_(0) {
  output_ = &state_->output;
}

ConfigBinder::ConfigBinder(std::shared_ptr<State> state, std::string prefix,
                           const toml::table* input, toml::table* output, std::size_t doc_section)
    : state_(std::move(state)),
      prefix_(std::move(prefix)),
      input_(input),
      output_(output),
      doc_section_(doc_section) {}

std::string ConfigBinder::path(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : prefix_ + "." + std::string(key);
}

ConfigBinder ConfigBinder::section(std::string_view name, std::string_view doc) {
  const std::string p = path(name);
  state_->bound.insert(p);
  const toml::table* in = nullptr;
  if (input_) {
    if (const toml::node* n = input_->get(name)) {
      in = n->as_table();
      if (!in) fail(name, n, "expected a table [" + p + "]");
    }
  }
  auto [it, inserted] = output_->insert(name, toml::table{});
  (void)inserted;
  state_->docs.push_back({p, std::string(doc), {}});
  return ConfigBinder(state_, p, in, it->second.as_table(), state_->docs.size() - 1);
}

const toml::node* ConfigBinder::lookup(std::string_view key) {
  state_->bound.insert(path(key));
  return input_ ? input_->get(key) : nullptr;
}

void ConfigBinder::fail(std::string_view key, const toml::node* given, const std::string& why) {
  std::string msg = path(key);
  if (given) msg += " = " + show(*given);
  msg += ": " + why;
  state_->errors.push_back(std::move(msg));
}

void ConfigBinder::document(std::string_view key, std::string_view doc, std::string_view constraint,
                            const toml::node& value) {
  std::string& t = state_->docs[doc_section_].text;
  t += "# " + std::string(doc);
  if (!constraint.empty()) t += " (" + std::string(constraint) + ")";
  t += "\n" + std::string(key) + " = " + show(value) + "\n";
}

void ConfigBinder::value(std::string_view key, double& v, Range<double> range,
                         std::string_view doc) {
  if (const toml::node* n = lookup(key)) {
    std::optional<double> got;
    if (auto d = n->value_exact<double>()) got = *d;
    if (auto i = n->value_exact<std::int64_t>()) got = static_cast<double>(*i);
    if (!got) {
      fail(key, n, "expected a number");
    } else if (!std::isfinite(*got) || *got < range.min || *got > range.max) {
      fail(key, n, "out of range " + rangeText(range));
    } else {
      v = *got;
    }
  }
  output_->insert_or_assign(key, v);
  document(key, doc, "range " + rangeText(range), toml::value<double>(v));
}

void ConfigBinder::value(std::string_view key, std::int64_t& v, Range<std::int64_t> range,
                         std::string_view doc) {
  if (const toml::node* n = lookup(key)) {
    auto i = n->value_exact<std::int64_t>();
    if (!i) {
      fail(key, n, "expected an integer");
    } else if (*i < range.min || *i > range.max) {
      fail(key, n, "out of range " + rangeText(range));
    } else {
      v = *i;
    }
  }
  output_->insert_or_assign(key, v);
  document(key, doc, "integer, range " + rangeText(range), toml::value<std::int64_t>(v));
}

void ConfigBinder::value(std::string_view key, int& v, Range<int> range, std::string_view doc) {
  std::int64_t wide = v;
  value(key, wide, Range<std::int64_t>{range.min, range.max}, doc);
  v = static_cast<int>(wide);
}

void ConfigBinder::value(std::string_view key, bool& v, std::string_view doc) {
  if (const toml::node* n = lookup(key)) {
    if (auto b = n->value_exact<bool>()) {
      v = *b;
    } else {
      fail(key, n, "expected true or false");
    }
  }
  output_->insert_or_assign(key, v);
  document(key, doc, "true or false", toml::value<bool>(v));
}

void ConfigBinder::value(std::string_view key, std::string& v, std::string_view doc) {
  if (const toml::node* n = lookup(key)) {
    if (auto s = n->value_exact<std::string>()) {
      v = *s;
    } else {
      fail(key, n, "expected a string");
    }
  }
  output_->insert_or_assign(key, v);
  document(key, doc, "", toml::value<std::string>(v));
}

void ConfigBinder::secret(std::string_view key, std::string& v, std::string_view doc) {
  if (const toml::node* n = lookup(key)) {
    if (auto s = n->value_exact<std::string>()) {
      v = *s;
    } else {
      fail(key, nullptr, "expected a string (the value is secret, not shown)");
    }
  }
  output_->insert_or_assign(key, std::string());
  document(key, doc, "secret: never printed", toml::value<std::string>(std::string()));
}

void ConfigBinder::retired(std::string_view key, std::string_view why) {
  if (const toml::node* n = lookup(key)) fail(key, n, "removed: " + std::string(why));
}

void ConfigBinder::choice(std::string_view key, std::string& v,
                          std::initializer_list<std::string_view> allowed, std::string_view doc) {
  choiceImpl(key, v, std::vector<std::string_view>(allowed), doc);
}

void ConfigBinder::choiceImpl(std::string_view key, std::string& v,
                              const std::vector<std::string_view>& allowed, std::string_view doc) {
  if (const toml::node* n = lookup(key)) {
    auto s = n->value_exact<std::string>();
    bool known = false;
    if (s)
      for (auto a : allowed) known = known || (a == *s);
    if (!s || !known) {
      fail(key, n, "expected one of " + joinAllowed(allowed));
    } else {
      v = *s;
    }
  }
  output_->insert_or_assign(key, v);
  document(key, doc, "one of " + joinAllowed(allowed), toml::value<std::string>(v));
}

void ConfigBinder::numberList(std::string_view key, double* v, std::size_t count,
                              Range<double> range, std::string_view doc) {
  if (const toml::node* n = lookup(key)) {
    const toml::array* arr = n->as_array();
    if (!arr || arr->size() != count) {
      fail(key, n, "expected a list of " + std::to_string(count) + " numbers");
    } else {
      std::vector<double> got;
      for (const toml::node& e : *arr) {
        std::optional<double> d;
        if (auto x = e.value_exact<double>()) d = *x;
        if (auto x = e.value_exact<std::int64_t>()) d = static_cast<double>(*x);
        if (!d || !std::isfinite(*d) || *d < range.min || *d > range.max) break;
        got.push_back(*d);
      }
      if (got.size() != count) {
        fail(key, n, "every element must be a number in " + rangeText(range));
      } else {
        for (std::size_t i = 0; i < count; ++i) v[i] = got[i];
      }
    }
  }
  toml::array out;
  for (std::size_t i = 0; i < count; ++i) out.push_back(v[i]);
  document(key, doc, std::to_string(count) + " numbers, each in " + rangeText(range), out);
  output_->insert_or_assign(key, std::move(out));
}

namespace {

void collectUnknown(const toml::table& t, const std::string& prefix,
                    const std::set<std::string, std::less<>>& bound,
                    std::vector<std::string>& out) {
  for (const auto& [k, node] : t) {
    const std::string p =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (!bound.count(p)) {
      out.push_back(p + ": unknown key" + (node.is_table() ? " (section)" : ""));
    } else if (const toml::table* sub = node.as_table()) {
      collectUnknown(*sub, p, bound, out);
    }
  }
}

}  // namespace

std::vector<std::string> ConfigBinder::problems() const {
  std::vector<std::string> out = state_->errors;
  if (input_) collectUnknown(*input_, prefix_, state_->bound, out);
  return out;
}

Status ConfigBinder::finish() const {
  ConfigErrors errors;
  for (const auto& p : problems()) errors.add(p, "");
  return errors.status();
}

void ConfigErrors::add(std::string_view key, std::string_view why) {
  std::string line(key);
  if (!why.empty()) line += ": " + std::string(why);
  lines_.push_back(std::move(line));
}

Status ConfigErrors::status() const {
  if (lines_.empty()) return {};
  std::string msg = "invalid configuration:";
  for (const auto& l : lines_) msg += "\n  " + l;
  return Error{msg};
}

const toml::table& ConfigBinder::effective() const {
  return state_->output;
}

std::string ConfigBinder::exampleToml() const {
  std::string out;
  for (const auto& s : state_->docs) {
    if (s.path.empty() && s.text.empty()) continue;
    if (!s.path.empty()) {
      if (!out.empty()) out += "\n";
      if (!s.doc.empty()) out += "# " + s.doc + "\n";
      out += "[" + s.path + "]\n";
    }
    out += s.text;
  }
  return out;
}

Result<toml::table> loadConfigFile(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    return Error{"config file '" + file.string() + "' does not exist or is not a file"};
  }
  try {
    return toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << "config file '" << file.string() << "' line " << e.source().begin.line << ", column "
      << e.source().begin.column << ": " << e.description();
    return Error{s.str()};
  }
}

Status applyConfigOverride(toml::table& table, std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    return Error{"override '" + std::string(assignment) + "' is not of the form key=value"};
  }
  const std::string key(assignment.substr(0, eq));
  const std::string text(assignment.substr(eq + 1));
  toml::table* t = &table;
  std::string_view rest = key;
  for (;;) {
    const auto dot = rest.find('.');
    if (dot == std::string_view::npos) break;
    const std::string part(rest.substr(0, dot));
    if (part.empty()) return Error{"override key '" + key + "' has an empty component"};
    toml::node* n = t->get(part);
    if (!n) n = t->insert(part, toml::table{}).first->second.as_table();
    if (!n || !n->is_table())
      return Error{"override key '" + key + "': '" + part + "' is not a table"};
    t = n->as_table();
    rest.remove_prefix(dot + 1);
  }
  if (rest.empty()) return Error{"override key '" + key + "' has an empty component"};
  const std::string leaf(rest);
  try {
    toml::table parsed = toml::parse("v = " + text);
    parsed.get("v")->visit([&](const auto& node) { t->insert_or_assign(leaf, node); });
  } catch (const toml::parse_error&) {
    t->insert_or_assign(leaf, text);
  }
  return {};
}

}  // namespace periscope::core
