#include "io/xml_file.h"

#include <fstream>
#include <iterator>

namespace uwbsim {

XmlFile::XmlFile(const std::string& path, const std::string& root_name, const InputError& if_missing) : path_(path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw if_missing;
  content_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  const pugi::xml_parse_result r = doc_.load_buffer(content_.data(), content_.size());
  if (!r) throw InputError(where(r.offset), "", std::string("malformed XML: ") + r.description(), "well-formed XML");
  const pugi::xml_node top = root();
  if (std::string(top.name()) != root_name)
    throw InputError(where(top.offset_debug()), top.name(), "wrong root element", "<" + root_name + "> as the root element");
}

std::string XmlFile::where(std::ptrdiff_t offset) const {
  int line = 1;
  for (std::ptrdiff_t i = 0; i < offset && i < static_cast<std::ptrdiff_t>(content_.size()); ++i)
    if (content_[static_cast<size_t>(i)] == '\n') ++line;
  return path_ + ":" + std::to_string(line);
}

}  // namespace uwbsim
