#pragma once
// softlab's plug-ins: the parts with heavy shared libraries (OpenCV's image
// and video codecs, Open MPI) live in shared objects of their own, opened on
// first use, so a command that draws nothing and runs on threads loads
// neither (OpenCV alone brings some 230 libraries and 0.16 s of start-up).
// A plug-in libsoftlab_NAME.so sits in lib/softlab beside the folder of the
// executable (bin/../lib/softlab once installed; build/lib/softlab in the
// build tree, where build/cli/softlab, build/tests/* and build/bench/* find
// it), or else in the build's own lib/softlab.

#include <string>

namespace softlab {

/// The address of `entry` in plug-in libsoftlab_<name>.so, opened once and
/// kept open; thread-safe. InputError naming the plug-in, what it is `for`,
/// where it was looked for and the loader's reason when it cannot be opened.
void* PluginEntry(const std::string& name, const std::string& entry, const std::string& purpose);

/// The folders PluginEntry looks in, first first.
std::string PluginFolders();

}  // namespace softlab
