// Preferences files (SPEC 8): a <parameters> XML read over the defaults, the errors presets
// (conf/errors/NAME.xml) and the fully resolved copy saved beside each log. The table of preferences
// itself, and the parsing of each value, are core/params.cpp's; this file only reads and writes.
#include <pugixml.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "../core/text.h"
#include "../radio/channel/obstacles.h"
#include "outputs.h"
#include "paths.h"
#include "uwbsim/error.h"
#include "uwbsim/params.h"
#include "xml_file.h"

namespace uwbsim {

namespace {

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '\r') o += "&#13;";  // a raw CR would be read back as a line end
    else o += c;
  }
  return o;
}

}  // namespace

void apply_errors_preset(Params& p, const std::string& name, const std::string& where) {
  const std::string root = data_root();
  const std::string path = (root.empty() ? std::string("conf") : root + "/conf") + "/errors/" + name + ".xml";
  const XmlFile file(path, "parameters",
                     InputError(where, "errors", "cannot open the preset " + path, "a readable conf/errors/" + name + ".xml"));
  const pugi::xml_node root_node = file.root();
  auto at = [&](ptrdiff_t offset) { return file.where(offset); };
  for (pugi::xml_node n = root_node.first_child(); n; n = n.next_sibling()) {
    if (n.type() != pugi::node_element) continue;
    const std::string key = n.name();
    if (key == "errors") throw InputError(at(n.offset_debug()), key, "a preset cannot set errors", "the preset's own values");
    std::string value = trim(n.text().as_string());
    if (const ParamInfo* e = param_info(key); e && e->type == "path") value = resolve_against(value, folder_of(path));
    set_param(p, key, value, at(n.offset_debug()));
  }
}

Params load_params_file(const std::string& path) {
  Params p = default_params();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path, "", "is a directory, not a preferences file", "a readable XML file (see --conf)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the preferences file", "a readable XML file (see --conf)");
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto line_of = [&content](ptrdiff_t offset) {
    int line = 1;
    for (ptrdiff_t i = 0; i < offset && i < static_cast<ptrdiff_t>(content.size()); ++i)
      if (content[static_cast<size_t>(i)] == '\n') ++line;
    return line;
  };
  pugi::xml_document doc;
  // parse_fragment keeps text outside the root element, so trailing text can be refused below.
  pugi::xml_parse_result r = doc.load_buffer(content.data(), content.size(), pugi::parse_default | pugi::parse_fragment);
  if (!r) {
    throw InputError(path + ":" + std::to_string(line_of(r.offset)), "", std::string("malformed XML: ") + r.description(),
                     "well-formed XML");
  }
  pugi::xml_node root = doc.document_element();
  // One <parameters> element and nothing else but comments and blanks around it (pugixml accepts more).
  for (pugi::xml_node n = doc.first_child(); n; n = n.next_sibling()) {
    if (n == root) continue;
    if (n.type() == pugi::node_comment || n.type() == pugi::node_declaration || n.type() == pugi::node_doctype) continue;
    if (n.type() == pugi::node_pcdata && trim(n.value()).empty()) continue;
    throw InputError(path + ":" + std::to_string(line_of(n.offset_debug())), n.type() == pugi::node_element ? n.name() : "",
                     n.type() == pugi::node_element ? "a second root element" : "text after the root element",
                     "one <parameters> element holding every preference");
  }
  if (std::string(root.name()) != "parameters")
    throw InputError(path + ":" + std::to_string(line_of(root.offset_debug())), root.name(), "wrong root element",
                     "<parameters> as the root element");
  std::set<std::string> seen;
  const std::string base_dir = folder_of(path);
  for (pugi::xml_node n = root.first_child(); n; n = n.next_sibling()) {
    if (n.type() != pugi::node_element) continue;
    const std::string where = path + ":" + std::to_string(line_of(n.offset_debug()));
    const std::string key = n.name();
    if (!seen.insert(key).second) throw InputError(where, key, "preference given twice", "each preference once");
    if (key == "obstacles" && n.first_child() && n.first_child().type() != pugi::node_pcdata) {
      // The one preference with XML structure: <obstacle> children (src/radio/channel/obstacles.h).
      p.obstacles = channel::parse_obstacles(
          n, [&](ptrdiff_t offset) { return path + ":" + std::to_string(line_of(offset)); });
      continue;
    }
    // A value is one piece of plain text: an element, CDATA or a second text piece (split by a
    // comment) would be dropped silently by n.text().
    int pieces = 0;
    for (pugi::xml_node c = n.first_child(); c; c = c.next_sibling()) {
      if (c.type() == pugi::node_element)
        throw InputError(where, key, "nested elements are not preferences", "<key>value</key>");
      if (c.type() == pugi::node_cdata)
        throw InputError(where, key, "CDATA in a value", "plain text (escape < and & as &lt; and &amp;)");
      if (c.type() == pugi::node_pcdata && ++pieces > 1)
        throw InputError(where, key, "the value is split (by a comment?)", "one piece of text <key>value</key>");
    }
    std::string value = trim(n.text().as_string());
    // A relative file name in a preferences file is relative to that file's folder, so a file
    // loads the same from any working directory (README "Paths").
    if (const ParamInfo* e = param_info(key); e && e->type == "path") value = resolve_against(value, base_dir);
    set_param(p, key, value, where);
  }
  return p;
}

std::string resolved_params_xml(const Params& p) {
  std::ostringstream out;
  out << "<?xml version=\"1.0\"?>\n<!-- fully resolved preferences of a run; load with --conf -->\n<parameters>\n";
  for (const ParamInfo& e : param_table()) {
    std::string v = param_value_text(p, e.key);
    // Absolute, so the copy loads the same files wherever it is (a relative name in it would be
    // read against its own folder).
    std::error_code cwd_ec;
    if (e.type == "path" && !v.empty()) v = resolve_against(v, std::filesystem::current_path(cwd_ec).string());
    if (e.key == "obstacles" && !p.obstacles.empty()) {  // the XML form: any material reads back the same
      out << "  <obstacles>\n" << channel::obstacles_xml(p.obstacles, "    ") << "  </obstacles>\n";
      continue;
    }
    out << "  <" << e.key << ">" << xml_escape(v) << "</" << e.key << ">\n";
  }
  out << "</parameters>\n";
  return out.str();
}

void write_resolved_params(const Params& p, const std::string& path) {
  // Built in memory and written through a temporary name, every write checked (OutputError).
  write_file_atomically(path, resolved_params_xml(p));
}

}  // namespace uwbsim
