// The text formats the tools write beside a log and read back: CSV fields (manifest.csv,
// summary.csv), JSON strings (summary.json, the browser viewer's data) and a whole file as
// text. In events/ because the solver's sweeps, analysis and replay all link it, and none of
// them links another.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace dem::text {

// The file's bytes; "" when it cannot be read (the callers compare or parse it, and say what
// is missing themselves).
std::string file_text(const std::filesystem::path& path);

// One CSV field: as it is, or quoted (RFC 4180, '"' doubled) when it holds a comma, a quote or
// a newline.
std::string csv_field(const std::string& value);
// The fields of one CSV line, unquoted.
std::vector<std::string> csv_fields(const std::string& line);

// A JSON string literal, quotes included: '"' and '\' escaped, control characters as \n or
// \u00XX.
std::string json_string(const std::string& value);

}  // namespace dem::text
