#include "store_export.hpp"

#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <ctime>
#include <initializer_list>
#include <map>
#include <set>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "rhr/sdk/input_limits.hpp"
#include "rhr/sdk/paths.hpp"

namespace rhr::apps {

namespace {

// --- writing -------------------------------------------------------------------------

bool valid_utf8(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    const std::size_t n = c < 0x80         ? 1
                          : (c >> 5) == 6  ? 2
                          : (c >> 4) == 14 ? 3
                          : (c >> 3) == 30 ? 4
                                           : 0;
    if (n == 0 || i + n > s.size()) return false;
    for (std::size_t k = 1; k < n; ++k) {
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 2) return false;
    }
    i += n;
  }
  return true;
}

// Whether `text`, written in `style`, reads back byte for byte.
bool survives(const std::string& text, YAML::EMITTER_MANIP style) {
  YAML::Emitter e;
  e << YAML::BeginMap << YAML::Key << "t" << YAML::Value << style << text << YAML::EndMap;
  if (!e.good()) return false;
  try {
    return YAML::Load(e.c_str())["t"].as<std::string>() == text;
  } catch (const YAML::Exception&) {
    return false;
  }
}

// A text field as a readable block when that reads back exactly, else quoted, else (bytes
// that are not UTF-8) base64 under KEY_base64.
void emit_text(YAML::Emitter& e, const std::string& key, const std::string& text) {
  if (valid_utf8(text)) {
    for (const auto style : {YAML::Literal, YAML::DoubleQuoted}) {
      if (survives(text, style)) {
        e << YAML::Key << key << YAML::Value << style << text;
        return;
      }
    }
  }
  e << YAML::Key << key + "_base64" << YAML::Value
    << YAML::Binary(reinterpret_cast<const unsigned char*>(text.data()), text.size());
}

void emit_map(YAML::Emitter& e, const std::string& key,
              const std::map<std::string, std::string>& values) {
  e << YAML::Key << key << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : values) e << YAML::Key << k << YAML::Value << YAML::DoubleQuoted << v;
  e << YAML::EndMap;
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string iso_time(double seconds) {
  const std::time_t t = static_cast<std::time_t>(seconds);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// --- reading -------------------------------------------------------------------------

// Reads one parsed export, failing with the file, line and column of the node at fault.
class Reader {
 public:
  Reader(std::string name, std::size_t file_bytes)
      : name_(std::move(name)),
        budget_(kExportExpansionFactor * file_bytes + kExportExpansionSlack) {}

  [[noreturn]] void fail(const YAML::Node& n, const std::string& what) const {
    const auto m = n.Mark();
    throw std::runtime_error(name_ + ":" + std::to_string(m.line + 1) + ":" +
                             std::to_string(m.column + 1) + ": " + what);
  }

  static FilePlace place(const YAML::Node& n) {
    const auto m = n.Mark();
    return {m.line + 1, m.column + 1};
  }

  // Walks the whole document as its readers below will, every alias expanded, before
  // they copy anything: refuses nesting deeper than kMaxExportDepth (an alias inside what
  // it names never ends), an expansion above the budget, keys that are not text or come
  // twice. Costs no memory, and time only up to the budget.
  void bound(const YAML::Node& n, std::size_t depth) {
    if (depth > kMaxExportDepth) {
      fail(n, "collections nested deeper than " + std::to_string(kMaxExportDepth) +
                  " levels (or an alias inside the collection it names)");
    }
    used_ += 1 + (n.IsScalar() ? n.Scalar().size() : 0);
    if (used_ > budget_) {
      fail(n, "the file expands through its aliases to more than " + std::to_string(budget_) +
                  " bytes (" + std::to_string(kExportExpansionFactor) +
                  " times its size plus 1 MiB, each alias counted as a copy of its anchor)");
    }
    if (n.IsSequence()) {
      for (const auto& item : n) bound(item, depth + 1);
    } else if (n.IsMap()) {
      std::set<std::string> keys;
      for (const auto& kv : n) {
        if (!kv.first.IsScalar()) fail(kv.first, "a mapping key must be text");
        if (!keys.insert(kv.first.Scalar()).second) {
          fail(kv.first, "key '" + kv.first.Scalar() + "' given twice in one mapping");
        }
        bound(kv.first, depth + 1);
        bound(kv.second, depth + 1);
      }
    }
  }

  // Refuses keys of `n` other than `allowed`.
  void only(const YAML::Node& n, std::initializer_list<const char*> allowed,
            const char* what) const {
    for (const auto& kv : n) {
      const std::string& key = kv.first.Scalar();
      bool known = false;
      for (const char* a : allowed) known = known || key == a;
      if (known) continue;
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(kv.first,
           std::string("unknown key '") + key + "' in " + what + " (it has " + list + ")");
    }
  }

  YAML::Node field(const YAML::Node& n, const char* key) const {
    if (!n.IsMap()) fail(n, "expected a mapping");
    const YAML::Node v = n[key];
    if (!v) fail(n, std::string("missing '") + key + "'");
    return v;
  }

  template <class T>
  T as(const YAML::Node& n, const char* key) const {
    const YAML::Node v = field(n, key);
    if (!v.IsScalar()) fail(v, std::string("'") + key + "' has the wrong type");
    try {
      return v.as<T>();
    } catch (const YAML::Exception&) {
      fail(v, std::string("'") + key + "' has the wrong type");
    }
  }

  std::map<std::string, std::string> strings(const YAML::Node& n, const char* key) const {
    const YAML::Node v = field(n, key);
    if (!v.IsMap()) fail(v, std::string("'") + key + "' must be a mapping");
    std::map<std::string, std::string> out;
    for (const auto& kv : v) {
      if (!kv.second.IsScalar())
        fail(kv.first, std::string("'") + key + "' must map names to text");
      out[kv.first.Scalar()] = kv.second.Scalar();
    }
    return out;
  }

  YAML::Node seq(const YAML::Node& n, const char* key) const {
    const YAML::Node v = field(n, key);
    if (!v.IsSequence()) fail(v, std::string("'") + key + "' must be a list");
    return v;
  }

  // `key`, or its bytes in base64 under KEY_base64, exactly one of the two.
  std::string text(const YAML::Node& n, const char* key) const {
    const std::string base64 = std::string(key) + "_base64";
    if (n.IsMap() && n[base64]) {
      if (n[key]) fail(n, std::string("both '") + key + "' and '" + base64 + "'");
      // yaml-cpp 0.7's decoder indexes its table with the signed byte: a byte above 0x7f
      // read far outside it (a crash). Only the base64 alphabet may reach it.
      const YAML::Node v = field(n, base64.c_str());
      if (v.IsScalar() &&
          v.Scalar().find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmn"
                                       "opqrstuvwxyz0123456789+/= \t\r\n") != std::string::npos) {
        fail(v, "'" + base64 + "' is not base64");
      }
      const auto b = as<YAML::Binary>(n, base64.c_str());
      return std::string(reinterpret_cast<const char*>(b.data()), b.size());
    }
    return as<std::string>(n, key);
  }

  ExportFile read(const YAML::Node& root) {
    if (!root.IsMap() || !root["format"] || !root["format"].IsScalar() ||
        root["format"].Scalar() != kExportFormat) {
      throw std::runtime_error(name_ + ": not an rhr store export (format: " + kExportFormat +
                               " missing)");
    }
    const int version = as<int>(root, "format_version");
    if (version < 1 || version > kExportVersion) {
      throw std::runtime_error(name_ + ": export format version " + std::to_string(version) +
                               "; this rhr reads up to " + std::to_string(kExportVersion));
    }
    bound(root, 0);
    only(root, {"format", "format_version", "source", "exported", "objects", "behaviours"},
         "an export");
    ExportFile in;
    for (const auto& o : seq(root, "objects")) read_object(o, in);
    for (const auto& b : seq(root, "behaviours")) {
      only(b, {"name", "goal", "steps"}, "a behaviour");
      sdk::Behaviour behaviour{as<std::string>(b, "name"), as<std::string>(b, "goal"), {}};
      for (const auto& s : seq(b, "steps")) {
        only(s, {"object", "task"}, "a behaviour step");
        behaviour.steps.push_back({as<std::string>(s, "object"), as<std::string>(s, "task")});
      }
      in.contents.behaviours.push_back(std::move(behaviour));
      in.behaviour_at.push_back(place(b));
    }
    return in;
  }

 private:
  void read_object(const YAML::Node& o, ExportFile& in) const {
    only(o, {"id", "name", "attributes", "skills"}, "an object");
    sdk::ObjectRecord object{as<std::string>(o, "id"), as<std::string>(o, "name"),
                             strings(o, "attributes")};
    std::map<std::string, YAML::Node> tasks;
    for (const auto& s : seq(o, "skills")) {
      only(s, {"task", "versions"}, "a skill");
      const std::string task = as<std::string>(s, "task");
      const auto [first, fresh] = tasks.emplace(task, s);
      if (!fresh) {
        const FilePlace p = place(first->second);
        fail(s, "task " + sdk::quoted(task) + " of object " + sdk::quoted(object.id) +
                    " given twice (first at " + name_ + ":" + std::to_string(p.line) + ":" +
                    std::to_string(p.column) + ")");
      }
      std::int64_t previous = 0;
      for (const auto& v : seq(s, "versions")) {
        only(v,
             {"version", "created_s", "taught_by", "robot", "demonstrations", "figures",
              "acknowledgements", "document", "document_base64"},
             "a skill version");
        sdk::SkillRecord rec;
        rec.object_id = object.id;
        rec.task = task;
        rec.version = as<std::int64_t>(v, "version");
        if (rec.version <= previous) {
          fail(v, "version " + std::to_string(rec.version) + " after version " +
                      std::to_string(previous) + ": versions must increase");
        }
        previous = rec.version;
        rec.created_s = as<double>(v, "created_s");
        rec.provenance.taught_by = as<std::string>(v, "taught_by");
        rec.provenance.robot = as<std::string>(v, "robot");
        rec.provenance.demonstrations = as<int>(v, "demonstrations");
        rec.provenance.figures = strings(v, "figures");
        rec.document = text(v, "document");
        for (const auto& a : seq(v, "acknowledgements")) {
          only(a, {"robot", "time_s"}, "an acknowledgement");
          in.contents.acknowledgements.push_back(
              {as<std::string>(a, "robot"), object.id, task, rec.version, as<double>(a, "time_s")});
          in.acknowledgement_at.push_back(place(a));
        }
        in.contents.versions.push_back(std::move(rec));
        in.version_at.push_back(place(v));
      }
    }
    in.contents.objects.push_back(std::move(object));
    in.object_at.push_back(place(o));
  }

  std::string name_;
  std::size_t budget_;
  std::size_t used_ = 0;
};

}  // namespace

FilePlace ExportFile::at(const sdk::ContentsItem& item) const {
  using Part = sdk::ContentsItem::Part;
  const std::vector<FilePlace>& places = item.part == Part::Object            ? object_at
                                         : item.part == Part::Version         ? version_at
                                         : item.part == Part::Acknowledgement ? acknowledgement_at
                                                                              : behaviour_at;
  return item.index < places.size() ? places[item.index] : FilePlace{};
}

std::string render_export(const sdk::StoreContents& contents, const std::string& source,
                          double exported_s) {
  // The versions of each object, by task in the order they come, and the receipts of each.
  std::map<std::string, std::vector<std::pair<std::string, std::vector<const sdk::SkillRecord*>>>>
      skills;
  for (const auto& v : contents.versions) {
    auto& tasks = skills[v.object_id];
    if (tasks.empty() || tasks.back().first != v.task) tasks.push_back({v.task, {}});
    tasks.back().second.push_back(&v);
  }
  std::map<std::tuple<std::string, std::string, std::int64_t>,
           std::vector<const sdk::Acknowledgement*>>
      receipts;
  for (const auto& a : contents.acknowledgements) {
    receipts[{a.object_id, a.task, a.version}].push_back(&a);
  }

  YAML::Emitter e;
  e << YAML::Comment("rhr shared knowledge store export: rhr store import --in FILE");
  e << YAML::BeginMap;
  e << YAML::Key << "format" << YAML::Value << kExportFormat;
  e << YAML::Key << "format_version" << YAML::Value << kExportVersion;
  e << YAML::Key << "source" << YAML::Value << YAML::DoubleQuoted << source;
  e << YAML::Key << "exported" << YAML::Value << iso_time(exported_s);
  e << YAML::Key << "objects" << YAML::Value << YAML::BeginSeq;
  for (const auto& object : contents.objects) {
    e << YAML::BeginMap;
    e << YAML::Key << "id" << YAML::Value << YAML::DoubleQuoted << object.id;
    e << YAML::Key << "name" << YAML::Value << YAML::DoubleQuoted << object.name;
    emit_map(e, "attributes", object.attributes);
    e << YAML::Key << "skills" << YAML::Value << YAML::BeginSeq;
    for (const auto& [task, versions] : skills[object.id]) {
      e << YAML::BeginMap;
      e << YAML::Key << "task" << YAML::Value << YAML::DoubleQuoted << task;
      e << YAML::Key << "versions" << YAML::Value << YAML::BeginSeq;
      for (const sdk::SkillRecord* s : versions) {
        e << YAML::BeginMap;
        e << YAML::Key << "version" << YAML::Value << s->version;
        e << YAML::Key << "created_s" << YAML::Value << number(s->created_s);
        e << YAML::Key << "taught_by" << YAML::Value << YAML::DoubleQuoted
          << s->provenance.taught_by;
        e << YAML::Key << "robot" << YAML::Value << YAML::DoubleQuoted << s->provenance.robot;
        e << YAML::Key << "demonstrations" << YAML::Value << s->provenance.demonstrations;
        emit_map(e, "figures", s->provenance.figures);
        e << YAML::Key << "acknowledgements" << YAML::Value << YAML::BeginSeq;
        for (const sdk::Acknowledgement* a : receipts[{s->object_id, s->task, s->version}]) {
          e << YAML::Flow << YAML::BeginMap << YAML::Key << "robot" << YAML::Value
            << YAML::DoubleQuoted << a->robot << YAML::Key << "time_s" << YAML::Value
            << number(a->time_s) << YAML::EndMap;
        }
        e << YAML::EndSeq;
        emit_text(e, "document", s->document);
        e << YAML::EndMap;
      }
      e << YAML::EndSeq << YAML::EndMap;
    }
    e << YAML::EndSeq << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::Key << "behaviours" << YAML::Value << YAML::BeginSeq;
  for (const auto& b : contents.behaviours) {
    e << YAML::BeginMap;
    e << YAML::Key << "name" << YAML::Value << YAML::DoubleQuoted << b.name;
    e << YAML::Key << "goal" << YAML::Value << YAML::DoubleQuoted << b.goal;
    e << YAML::Key << "steps" << YAML::Value << YAML::BeginSeq;
    for (const auto& s : b.steps) {
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "object" << YAML::Value
        << YAML::DoubleQuoted << s.object_id << YAML::Key << "task" << YAML::Value
        << YAML::DoubleQuoted << s.task << YAML::EndMap;
    }
    e << YAML::EndSeq << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  if (!e.good()) throw std::runtime_error("cannot write the export: " + e.GetLastError());
  return std::string(e.c_str()) + "\n";
}

ExportFile parse_export(const std::string& text, const std::string& name) {
  if (text.size() > kMaxExportBytes) {
    throw std::runtime_error(name + ": " + std::to_string(text.size()) + " bytes, above the " +
                             std::to_string(kMaxExportBytes) + " an export may have");
  }
  // Nesting is bounded before yaml-cpp, whose parser recurses, sees the text.
  if (const auto problem = sdk::check_yaml_nesting(text)) {
    throw std::runtime_error(problem->str(name));
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(name + ":" + std::to_string(e.mark.line + 1) + ":" +
                             std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  Reader r(name, text.size());
  try {
    return r.read(root);
  } catch (const YAML::Exception& e) {
    // A conversion the checks above did not foresee: still with its place.
    throw std::runtime_error(name + ":" + std::to_string(e.mark.line + 1) + ":" +
                             std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

ExportFile read_export(const std::string& path) {
  std::string text;
  try {
    text = sdk::read_data_file(path, kMaxExportBytes);
  } catch (const sdk::DataFileError& e) {
    throw std::runtime_error(e.what());
  }
  return parse_export(text, path);
}

}  // namespace rhr::apps
