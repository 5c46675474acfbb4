#pragma once
// Reading any trajectory file softlab meets, and the plain CSV export:
//  - Vicon Nexus CSV exports: the Trajectories section (rate line,
//    Subject:Marker names over their X/Y/Z columns, the Frame,Sub Frame,X,Y,Z
//    header, a units row), with a UTF-8 byte-order mark, CRLF, gaps as empty
//    cells, a trailing count column, other sections (Devices, Model Outputs)
//    skipped, and ';' as delimiter.
//  - softlab's trace.csv (softlab replay): time_s,<marker>_x,_y,_z,... in metres.
//  - C3D (mocap.h).

#include <string>

#include "softlab/validate/mocap.h"

namespace softlab {

/// Parses a Nexus CSV export; InputError "origin:line: what" otherwise.
MocapData ParseNexusCsv(const std::string& text, const std::string& origin);

/// Parses a trace.csv; its samples must be evenly spaced (the rate comes from them).
MocapData ParseTraceCsv(const std::string& text, const std::string& origin);

/// Reads a .c3d, a Nexus .csv or a trace.csv (told apart by content).
MocapData ReadMocapFile(const std::string& path);

/// frame,time_s,<label>_x,<label>_y,<label>_z,... in metres; gaps empty; RFC 4180 quoting.
std::string MocapCsv(const MocapData& data);

/// A Vicon Nexus CSV export of `data`: the Trajectories section in
/// millimetres (4 decimals), CRLF, gaps as empty cells, Sub Frame 0. A
/// non-empty `description` goes first, in a section of its own
/// ("Description", then the text on one line), which readers skip.
std::string NexusCsv(const MocapData& data, const std::string& description = "");

}  // namespace softlab
