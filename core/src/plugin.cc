#include "softlab/core/plugin.h"

#include <dlfcn.h>
#include <limits.h>
#include <unistd.h>

#include <map>
#include <mutex>
#include <vector>

#include "softlab/core/error.h"
#include "softlab/core/io.h"

#ifndef SOFTLAB_PLUGIN_DIR
#define SOFTLAB_PLUGIN_DIR ""
#endif

namespace softlab {
namespace {

std::vector<std::string> Folders() {
  std::vector<std::string> folders;
  char self[PATH_MAX];
  const ssize_t length = readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (length > 0) {
    std::string exe(self, static_cast<size_t>(length));
    const size_t slash = exe.rfind('/');
    if (slash != std::string::npos) folders.push_back(exe.substr(0, slash) + "/../lib/softlab");
  }
  const std::string built = SOFTLAB_PLUGIN_DIR;
  if (!built.empty() && (folders.empty() || folders.front() != built)) folders.push_back(built);
  return folders;
}

}  // namespace

std::string PluginFolders() {
  std::string text;
  for (const std::string& folder : Folders()) text += (text.empty() ? "" : ", ") + folder;
  return text;
}

void* PluginEntry(const std::string& name, const std::string& entry, const std::string& purpose) {
  static std::mutex mutex;
  static std::map<std::string, void*> opened;  // by file name; never closed
  const std::lock_guard<std::mutex> lock(mutex);
  const std::string file = "libsoftlab_" + name + ".so";
  void*& handle = opened[file];
  std::string reason = "not found";
  for (const std::string& folder : Folders()) {
    if (handle != nullptr) break;
    const std::string path = JoinPath(folder, file);
    if (!FileExists(path)) continue;
    handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) reason = dlerror();
  }
  if (handle == nullptr) {
    throw InputError("cannot open softlab's plug-in " + file + " (" + purpose + ") in " + PluginFolders() + ": " +
                     reason + " (rebuild softlab, or reinstall it with its lib/softlab folder)");
  }
  void* address = dlsym(handle, entry.c_str());
  if (address == nullptr) throw InputError("softlab's plug-in " + file + " has no entry '" + entry + "'");
  return address;
}

}  // namespace softlab
