// A preferences-style XML file read whole, with "file:line" for every error (SPEC 8: bad input names
// the file, the line and the key). One reader for the channel laws, the placement laws and the presets.
#pragma once
#include <pugixml.hpp>

#include <cstddef>
#include <string>

#include "uwbsim/error.h"

namespace uwbsim {

class XmlFile {
 public:
  /// Reads and parses `path`. Throws `if_missing` when it cannot be opened, and an InputError at the
  /// offending line when it is not well-formed or its root element is not `root_name`.
  XmlFile(const std::string& path, const std::string& root_name, const InputError& if_missing);
  XmlFile(const XmlFile&) = delete;
  XmlFile& operator=(const XmlFile&) = delete;

  /// The document's root element (named root_name).
  pugi::xml_node root() const { return doc_.document_element(); }
  /// "path:line" of a byte offset in the file (a node's offset_debug()).
  std::string where(std::ptrdiff_t offset) const;

 private:
  std::string path_, content_;
  pugi::xml_document doc_;
};

}  // namespace uwbsim
