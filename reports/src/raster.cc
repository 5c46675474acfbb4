#include "raster.h"

#include "softlab/core/plugin.h"

namespace softlab::raster {

const Backend& Raster() {
  static const Backend* backend = [] {
    using Entry = const Backend* (*)();
    const auto entry = reinterpret_cast<Entry>(PluginEntry("opencv", "softlab_opencv_backend", "images and video"));
    return entry();
  }();
  return *backend;
}

}  // namespace softlab::raster
