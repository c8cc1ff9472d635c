#pragma once
// The trace and the metrics of a run as a MATLAB MAT file (version 5, through libmatio):
// `difflock simulate --trace-format mat` writes DIR/trace.mat instead of DIR/trace.csv, and
// `difflock sweep --traces --trace-format mat` one per run (library difflock::trace_mat).
//
// Variables of trace.mat:
// - one per trace column (Trace::names(), the columns of trace.csv, same order), named by
//   matlab_names() below. Real columns are R x 1 double (NaN where trace.csv has "nan"),
//   flag columns R x 1 double 0/1 (what trace.csv's 0/1 read back as), the phase column an
//   R x 1 cell array of char row vectors holding the same phase names as trace.csv
//   ("inactive", "sync_ia", ...), for MATLAB's categorical() or strcmp().
// - `trace_columns`: an N x 2 cell array of char, row k = {trace.csv name, variable name}
//   of column k, so a program can go from either spelling to the other.
// - `metrics`: a 1 x 1 struct holding metrics.json (the same JSON object), converted the
//   way MATLAB's jsondecode() converts it: an object is a 1 x 1 struct (its keys mapped to
//   field names by the same rule), a number a double, true/false a logical, a string a
//   char row vector, null an empty 0 x 0 double ([]); an array of numbers (nulls as NaN)
//   an n x 1 double, of booleans an n x 1 logical, any other array an n x 1 cell.
//   Integers become doubles (exact up to 2^53, as in MATLAB).
//
// The file header text is fixed (no date), so the file is a function of the trace and the
// metrics alone; data elements are zlib-compressed (MATLAB and scipy read them).
//
// Name rule (MATLAB accepts a letter first, then letters, digits and '_', at most 63
// characters; keywords are not names). For each name in order:
//   1. every byte outside [A-Za-z0-9_] becomes '_' (a non-ASCII UTF-8 character gives one
//      '_' per byte);
//   2. a name that does not start with a letter, or that is a MATLAB keyword (iskeyword:
//      "end", "for", ...), gets the prefix "x" (an empty name becomes "x");
//   3. it is cut to 63 characters;
//   4. a name equal to an earlier result or to a reserved name (for trace.mat: "metrics" and
//      "trace_columns") gets the suffix "_2", or "_3", ... the first that is free, its base
//      cut so the whole stays within 63 characters.
// The result is one valid, distinct MATLAB name per input; a name that is already valid
// and free is kept as it is (every column difflock writes today is).

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "difflock/sim/trace.hpp"

namespace difflock::sim {

/// How `simulate` and `sweep --traces` write the trace: trace.csv or trace.mat.
enum class TraceFormat : std::uint8_t { csv, mat };

/// The MATLAB variable names of `names` by the rule of the file comment: valid, distinct
/// from each other and from every entry of `reserved` (which must themselves be valid).
std::vector<std::string> matlab_names(const std::vector<std::string>& names,
                                      const std::vector<std::string>& reserved = {});

/// Writes `trace` and `metrics` (a JSON object) to `path` as the MAT v5 file described
/// above, through a temporary file beside it and a rename (a reader never sees a partial
/// file; a failure leaves no temporary behind). Throws std::runtime_error when the file
/// system or libmatio refuses. libmatio's own log output is silenced (the library does not
/// print); its failures surface as the exception.
void write_trace_mat(const std::filesystem::path& path, const Trace& trace,
                     const nlohmann::json& metrics);

}  // namespace difflock::sim
