// The options and schemas of priors/import_prior.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "priors/depth_normalize.h"

namespace dul {

struct ImportOptions {
  std::string root;
  std::string suffix;  // e.g. "_depth"; default ".<kind>"
  std::string space = "inverse_depth";
  DepthNorm normalization = DepthNorm::MinMax;
  template <class V>
  void visit(V& v) {
    v("root", root, "folder mirroring the image tree");
    v("suffix", suffix, "file name suffix before the extension; empty: .edge, .semantic or .depth");
    v("space", space, "depth files: depth or inverse_depth");
    v("normalization", normalization, "depth files: min_max or ssi");
  }
  void validate() const {
    require(!root.empty(), "root", "must name the folder to import from");
    require(space == "depth" || space == "inverse_depth", "space", "must be depth or inverse_depth");
  }
};

inline const PluginSchema<ImportOptions> kImportSchema(
    "prior", "import", "maps computed elsewhere (PNG or NPY), from a folder mirroring the image tree");

}  // namespace dul
